// Results for the coupler, written into the new time folder every step:
// U (interstitial), p_rgh (kinematic), gradp_rgh and divTau. At the case's
// output interval every field is written as well.
{
    gradp_rgh = fvc::grad(p_rgh);
    divTau = fvc::laplacian(nu, U);
    p = p_rgh + gh;

    // Fluxes through the inlet and outlet, and the continuity error: global
    // sums. Each rank sums its own faces of the two patches (every rank has
    // every original patch, maybe with no faces; the processor patches, which
    // differ between ranks, are not visited), then one reduction each.
    inflow = 0;
    outflow = 0;
    forAll(mesh.boundary(), patchi)
    {
        const word& name = mesh.boundary()[patchi].name();
        if (name == "inlet")
        {
            inflow -= sum(phi.boundaryField()[patchi]);
        }
        else if (name == "outlet")
        {
            outflow += sum(phi.boundaryField()[patchi]);
        }
    }
    reduce(inflow, sumOp<scalar>());
    reduce(outflow, sumOp<scalar>());
    const scalar storage =
        gSum
        (
            (voidfraction.primitiveField() - voidfraction.oldTime().primitiveField())
           *mesh.V().field()
        )/runTime.deltaTValue();
    continuityError =
        mag(inflow - outflow - storage)/max(mag(inflow), VSMALL);

    if (!std::isfinite(gSum(mag(U.primitiveField()))) || !std::isfinite(gSum(p_rgh.primitiveField())))
    {
        FatalErrorInFunction
            << "non-finite velocity or pressure at time " << runTime.timeName()
            << exit(FatalError);
    }

    U.write();
    p_rgh.write();
    gradp_rgh.write();
    divTau.write();
    if (runTime.writeTime())
    {
        runTime.write();
    }
}
