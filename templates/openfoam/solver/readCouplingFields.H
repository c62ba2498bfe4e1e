// Re-read the coupler's void fraction, Ksl and Us from the new time folder:
// constructed MUST_READ and not registered, so a missing or malformed file is
// a fatal error naming it. The values replace those of the solver's own
// fields (the void fraction's previous values become its old time level).
{
    const volScalarField epsNew
    (
        IOobject
        (
            "voidfraction",
            runTime.timeName(),
            mesh,
            IOobject::MUST_READ,
            IOobject::NO_WRITE,
            false
        ),
        mesh
    );
    const volScalarField KslNew
    (
        IOobject
        (
            "Ksl",
            runTime.timeName(),
            mesh,
            IOobject::MUST_READ,
            IOobject::NO_WRITE,
            false
        ),
        mesh
    );
    const volVectorField UsNew
    (
        IOobject
        (
            "Us",
            runTime.timeName(),
            mesh,
            IOobject::MUST_READ,
            IOobject::NO_WRITE,
            false
        ),
        mesh
    );

    if
    (
        epsNew.dimensions() != voidfraction.dimensions()
     || KslNew.dimensions() != Ksl.dimensions()
     || UsNew.dimensions() != Us.dimensions()
    )
    {
        FatalErrorInFunction
            << "coupling field dimensions at time " << runTime.timeName()
            << ": voidfraction " << epsNew.dimensions()
            << ", Ksl " << KslNew.dimensions()
            << ", Us " << UsNew.dimensions()
            << "; expected " << voidfraction.dimensions() << ", "
            << Ksl.dimensions() << ", " << Us.dimensions()
            << exit(FatalError);
    }

    forAll(epsNew, celli)
    {
        const scalar e = epsNew[celli];
        const scalar k = KslNew[celli];
        if (!(e > 0 && e <= 1) || !(k >= 0) || !std::isfinite(k))
        {
            FatalErrorInFunction
                << "bad coupling field in cell " << celli << " at time "
                << runTime.timeName() << ": voidfraction " << e
                << ", Ksl " << k << " (need 0 < eps <= 1, Ksl >= 0)"
                << exit(FatalError);
        }
    }

    voidfraction.primitiveFieldRef() = epsNew.primitiveField();
    voidfraction.correctBoundaryConditions();
    if (firstStep)
    {
        voidfraction.oldTime().primitiveFieldRef() = voidfraction.primitiveField();
        voidfraction.oldTime().correctBoundaryConditions();
        firstStep = false;
    }
    Ksl.primitiveFieldRef() = KslNew.primitiveField();
    Ksl.correctBoundaryConditions();
    Us.primitiveFieldRef() = UsNew.primitiveField();
    Us.correctBoundaryConditions();
}
