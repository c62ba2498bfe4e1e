// Fields of fracsealFoam. Pressures are kinematic (m2/s2); Ksl is dynamic
// (kg m^-3 s^-1) and divided by rho where it enters.

Info<< "Reading transportProperties" << endl;
IOdictionary transportProperties
(
    IOobject
    (
        "transportProperties",
        runTime.constant(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    )
);
const dimensionedScalar nu("nu", dimViscosity, transportProperties);
const dimensionedScalar rho("rho", dimDensity, transportProperties);

#include "readGravitationalAcceleration.H"

// g.x at the cell centres: p/rho = p_rgh + gh.
const volScalarField gh("gh", g & mesh.C());

Info<< "Reading p_rgh" << endl;
volScalarField p_rgh
(
    IOobject
    (
        "p_rgh",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);
mesh.setFluxRequired(p_rgh.name());

Info<< "Reading U (interstitial velocity)" << endl;
volVectorField U
(
    IOobject
    (
        "U",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::AUTO_WRITE
    ),
    mesh
);

// The coupling fields at the start; each step replaces their values with the
// coupler's files (readCouplingFields.H).
Info<< "Reading voidfraction, Ksl, Us" << endl;
volScalarField voidfraction
(
    IOobject
    (
        "voidfraction",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    ),
    mesh
);
// Keep the previous step's void fraction for d(eps)/dt.
voidfraction.oldTime();

volScalarField Ksl
(
    IOobject
    (
        "Ksl",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    ),
    mesh
);

volVectorField Us
(
    IOobject
    (
        "Us",
        runTime.timeName(),
        mesh,
        IOobject::MUST_READ,
        IOobject::NO_WRITE
    ),
    mesh
);

// Superficial face flux eps_f (U_f . S_f).
surfaceScalarField phi
(
    IOobject
    (
        "phi",
        runTime.timeName(),
        mesh,
        IOobject::READ_IF_PRESENT,
        IOobject::AUTO_WRITE
    ),
    fvc::interpolate(voidfraction)*fvc::flux(U)
);
// Keep the previous step's flux for the ddtCorr of pEqn.H.
phi.oldTime();

// Full pressure p/rho, for post-processing.
volScalarField p
(
    IOobject
    (
        "p",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    p_rgh + gh
);

// For the coupler: grad(p_rgh) (kinematic) and the viscous stress divergence
// of the interstitial flow, laplacian(nu, U) (m/s2).
volVectorField gradp_rgh
(
    IOobject
    (
        "gradp_rgh",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    fvc::grad(p_rgh)
);

volVectorField divTau
(
    IOobject
    (
        "divTau",
        runTime.timeName(),
        mesh,
        IOobject::NO_READ,
        IOobject::AUTO_WRITE
    ),
    fvc::laplacian(nu, U)
);

// Step report.
scalar inflow = 0;
scalar outflow = 0;
scalar continuityError = 0;

// The first step takes the coupler's first void fraction as its old level
// too (no volume source from the initial state), as the native solver does.
// A restart from a checkpoint (fracsealRestart in controlDict, set by the coupler)
// read the previous step's void fraction as its old time level: d(eps)/dt of the
// first step after it is that of the run that went on.
bool firstStep =
    !runTime.controlDict().lookupOrDefault<bool>("fracsealRestart", false);
