// Momentum of the interstitial velocity U (model A), without the pressure
// gradient. The continuity residual times U is taken out, so the matrix is
// the non-conservative form d(eps)/dt U + ... consistent with the coupler's
// eps. The drag -Ksl/rho (U - Us) is implicit in U. As in the native solver,
// the viscous term is the laplacian alone: CFDEM's explicit transpose part
// div(eps nu dev2(grad U^T)) vanishes for eps = 1 and is left out.

const volScalarField KslByRho("KslByRho", Ksl/rho);
const volScalarField epsNu("epsNu", voidfraction*nu);

fvVectorMatrix UEqn
(
    fvm::ddt(voidfraction, U)
  + fvm::div(phi, U)
  - fvm::Sp(fvc::ddt(voidfraction) + fvc::div(phi), U)
  - fvm::laplacian(epsNu, U)
  + fvm::Sp(KslByRho, U)
 ==
    KslByRho*Us
);

if (piso.momentumPredictor())
{
    solve(UEqn == -voidfraction*fvc::grad(p_rgh));
}
