// One PISO corrector: from A U = H - eps grad(p_rgh),
//     U   = HbyA - (eps/A) grad(p_rgh)
//     phi = eps_f (HbyA_f . S_f + ddt correction) - eps_f (eps/A)_f snGrad(p_rgh) |S_f|
// and continuity d(eps)/dt + div(phi) = 0 gives the pressure equation.
{
    const volScalarField rAU("rAU", 1.0/UEqn.A());
    const volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p_rgh));
    const surfaceScalarField epsf("epsf", fvc::interpolate(voidfraction));
    const surfaceScalarField rAUepsf
    (
        "rAUepsf",
        fvc::interpolate(rAU*voidfraction)
    );

    surfaceScalarField phiHbyA
    (
        "phiHbyA",
        epsf*(fvc::flux(HbyA) + rAUepsf*fvc::ddtCorr(U, phiU))
    );

    while (piso.correctNonOrthogonal())
    {
        fvScalarMatrix pEqn
        (
            fvm::laplacian(epsf*rAUepsf, p_rgh)
         ==
            fvc::div(phiHbyA) + fvc::ddt(voidfraction)
        );

        const solverPerformance sp =
            pEqn.solve(mesh.solver(p_rgh.select(piso.finalInnerIter())));
        pressureIterations += sp.nIterations();

        if (piso.finalNonOrthogonalIter())
        {
            phi = phiHbyA - pEqn.flux();
        }
    }

    U = HbyA - rAU*voidfraction*fvc::grad(p_rgh);
    U.correctBoundaryConditions();
    phiU = phi/epsf;
}
