// One PISO corrector, the native solver's formulation (src/fluid/native):
//     U   = HbyA - (eps/A) grad(p_rgh),       HbyA = H/A
//     phi = eps_f phiHbyA - (eps^2/A)_f snGrad(p_rgh) |S_f|
//     phiHbyA = HbyA_f . S_f + (eps^n/(A dt))_f (phi^n/eps_f^n - U^n_f . S_f)
// and continuity d(eps)/dt + div(phi) = 0 gives the pressure equation.
// The second term of phiHbyA is ddtCorr with coefficient 1 on the interstitial
// flux phi/eps_f (as cfdemSolverPiso applies it, then weighted by eps_f): the
// time part of HbyA_f . S_f is replaced by the old face flux, so the Rhie-Chow
// damping no longer vanishes as dt shrinks and the steady state does not
// depend on the step (Choi 1999). On the eps-weighted flux itself it would be
// a spurious source (eps_f - 1) U/dt wherever eps < 1. It is zero where HbyA
// takes U's boundary value (inlet, walls) and applied on the outlet. Stock
// fvc::ddtCorr is not used: its coupling coefficient 1 - |phiCorr|/|phi|
// switches the correction off where pressure and velocity decouple (stock
// pisoFoam ripples on 5-cell wedges), and it is zero on the outlet too (a
// mixed patch 'fixesValue').
{
    const volScalarField rAU("rAU", 1.0/UEqn.A());
    const volVectorField HbyA(constrainHbyA(rAU*UEqn.H(), U, p_rgh));
    const surfaceScalarField epsf("epsf", fvc::interpolate(voidfraction));
    const surfaceScalarField rAUeps2f
    (
        "rAUeps2f",
        fvc::interpolate(rAU*voidfraction*voidfraction)
    );

    const volScalarField& epsOld = voidfraction.oldTime();
    surfaceScalarField ddtCorrFlux
    (
        "ddtCorrFlux",
        fvc::interpolate(rAU*epsOld)/runTime.deltaT()
       *(phi.oldTime()/fvc::interpolate(epsOld) - fvc::flux(U.oldTime()))
    );
    forAll(ddtCorrFlux.boundaryField(), patchi)
    {
        // Where HbyA takes U's boundary value (constrainHbyA: fixedValue,
        // noSlip), not on the inletOutlet outlet, whose mixed type says it
        // fixesValue.
        if (!U.boundaryField()[patchi].assignable())
        {
            ddtCorrFlux.boundaryFieldRef()[patchi] = 0;
        }
    }

    surfaceScalarField phiHbyA("phiHbyA", epsf*(fvc::flux(HbyA) + ddtCorrFlux));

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
