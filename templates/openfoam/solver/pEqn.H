// One PISO corrector, the native solver's formulation (src/fluid/native):
//     U   = HbyA - (eps/A) grad(p_rgh),       HbyA = H/A
//     phi = eps_f HbyA_f . S_f - (eps^2/A)_f snGrad(p_rgh) |S_f|
// and continuity d(eps)/dt + div(phi) = 0 gives the pressure equation.
// No ddtCorr in the face flux: the Rhie-Chow damping then scales with 1/A, so
// a steady state depends a little on the step (+0.65 % in the wedge's
// pressure drop at 10 mPa s between dt = 1e-2 s and 1e-5 s); stock icoFoam,
// with ddtCorr, sits 0.2 % higher at dt = 1e-4 s.
{
    const volScalarField rAU("rAU", 1.0/UEqn.A());
    const volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p_rgh));
    const surfaceScalarField epsf("epsf", fvc::interpolate(voidfraction));
    const surfaceScalarField rAUeps2f
    (
        "rAUeps2f",
        fvc::interpolate(rAU*voidfraction*voidfraction)
    );

    surfaceScalarField phiHbyA("phiHbyA", epsf*fvc::flux(HbyA));

    while (piso.correctNonOrthogonal())
    {
        fvScalarMatrix pEqn
        (
            fvm::laplacian(rAUeps2f, p_rgh)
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
}
