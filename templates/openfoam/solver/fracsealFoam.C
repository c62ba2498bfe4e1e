/*---------------------------------------------------------------------------*\
  fracsealFoam: fracseal's volume-averaged incompressible solver (CFDEM's
  "model A"), driven one CFD step at a time by fracseal's coupler.

  Written for fracseal; compiled at set-up (scripts/setup-openfoam.sh) against
  Debian's OpenFOAM v1912 libraries.

  Equations (kinematic, p_rgh = p/rho - g.x; gravity drops out for a fluid of
  constant density):
      d(eps)/dt + div(phi) = 0,                phi = eps_f (U_f . S_f)
      d(eps U)/dt + div(phi U) - div(eps nu grad U)
          = -eps grad(p_rgh) - (Ksl/rho) (U - Us)
  solved with PISO: Ksl/rho sits on the momentum matrix diagonal (implicit
  drag) and so in the pressure equation's 1/A.

  The exchange with the coupler (stdin/stdout, one line each; stdout also
  carries OpenFOAM's log, so protocol lines start with "FRACSEAL "):
      solver:  FRACSEAL ready <time>            (mesh and fields read)
      coupler: step <dt> [inlet-velocity <ux> <uy> <uz> | inlet-pressure <p>]
               (the inlet patch's fixed U, or its fixed kinematic p_rgh, from
               this step on; the case's 0/ files set which one it has)
      solver:  FRACSEAL want <time>             (the new time's name)
      coupler: writes <time>/voidfraction, Ksl, Us atomically, then: go
      solver:  FRACSEAL done <time> <inflow> <outflow> <continuity error>
                             <pressure iterations>
               after writing <time>/U, p_rgh, gradp_rgh, divTau
      coupler: write                            (a checkpoint: every field now)
      solver:  FRACSEAL wrote <time>
      coupler: end                              (final write, exit 0)
  End of input, an unknown command, a missing or malformed field file, or a
  non-finite result ends the solver with an error on stderr, never a hang.

  Decomposed (mpirun -np N fracsealFoam -parallel, after decomposePar): only
  the master reads stdin (OpenMPI forwards it to rank 0) and broadcasts each
  line to every rank, only the master answers, and the flows and continuity
  figures are global sums. Every rank reads and writes its own
  processorK/<time>/ files (the coupler maps them to the global cell order
  with cellProcAddressing), and every rank has written its files before the
  master answers 'done', 'wrote' or 'bye'. A fatal error on any rank aborts
  them all (MPI_Abort), which ends mpirun and so the coupler's wait.
\*---------------------------------------------------------------------------*/

#include "fvCFD.H"
#include "pisoControl.H"
#include "fixedValueFvPatchFields.H"

#include <deque>
#include <iostream>
#include <sstream>
#include <string>

namespace
{

// The next line from the coupler, read by the master and broadcast to every
// rank. End of input means the coupler is gone.
std::string readCommand()
{
    Foam::string line;
    label ok = 1;
    if (Foam::Pstream::master())
    {
        std::string read;
        if (std::getline(std::cin, read))
        {
            line = read;
        }
        else
        {
            ok = 0;
        }
    }
    if (Foam::Pstream::parRun())
    {
        Foam::Pstream::scatter(ok);
        Foam::Pstream::scatter(line);
    }
    if (!ok)
    {
        FatalErrorInFunction
            << "standard input closed: the coupler is gone"
            << Foam::exit(Foam::FatalError);
    }
    return line;
}

// Wait until every rank got here (each has closed the files it wrote).
void synchronise()
{
    if (Foam::Pstream::parRun())
    {
        Foam::returnReduce(Foam::label(1), Foam::sumOp<Foam::label>());
    }
}

// A protocol line from the master, flushed at once.
void tell(const std::string& what)
{
    synchronise();
    if (Foam::Pstream::master())
    {
        std::cout << "FRACSEAL " << what << std::endl;
    }
}

} // namespace


int main(int argc, char *argv[])
{
    argList::addNote
    (
        "fracseal's volume-averaged PISO solver (CFDEM model A), driven one"
        " step at a time over stdin/stdout by fracseal's coupler"
    );
    #include "setRootCase.H"
    #include "createTime.H"
    #include "createMesh.H"

    pisoControl piso(mesh);

    #include "createFields.H"

    // Exchange-only time folders still on disk, oldest first; full-output
    // (write) times are kept.
    const label keepTimes =
        runTime.controlDict().lookupOrDefault<label>("fracsealKeepTimes", 3);
    std::deque<fileName> exchangeTimes;

    tell("ready " + runTime.timeName());

    while (true)
    {
        std::istringstream command(readCommand());
        std::string verb;
        command >> verb;

        if (verb == "end")
        {
            runTime.writeNow();
            tell("bye");
            break;
        }
        if (verb == "write")
        {
            // A checkpoint of the coupler: U, p_rgh and phi of the current time,
            // from which a restart (startTime = this time) goes on.
            runTime.writeNow();
            tell("wrote " + runTime.timeName());
            continue;
        }
        if (verb != "step")
        {
            FatalErrorInFunction
                << "unknown command '" << verb.c_str()
                << "' (expected 'step <dt>', 'write' or 'end')" << exit(FatalError);
        }
        double dt = 0;
        if (!(command >> dt) || !(dt > 0) || !std::isfinite(dt))
        {
            FatalErrorInFunction
                << "'step' needs a positive time step" << exit(FatalError);
        }

        std::string inletWhat;
        if (command >> inletWhat)
        {
            const label inletI = mesh.boundaryMesh().findPatchID("inlet");
            if (inletI < 0)
            {
                FatalErrorInFunction
                    << "'" << inletWhat.c_str() << "' but the case has no inlet patch"
                    << exit(FatalError);
            }
            if (inletWhat == "inlet-velocity")
            {
                double ux = 0, uy = 0, uz = 0;
                if
                (
                    !(command >> ux >> uy >> uz)
                 || !std::isfinite(ux) || !std::isfinite(uy) || !std::isfinite(uz)
                )
                {
                    FatalErrorInFunction
                        << "'inlet-velocity' needs three finite numbers"
                        << exit(FatalError);
                }
                if (!isA<fixedValueFvPatchVectorField>(U.boundaryField()[inletI]))
                {
                    FatalErrorInFunction
                        << "'inlet-velocity' but the inlet's U is "
                        << U.boundaryField()[inletI].type()
                        << " (the case was generated for another inlet mode)"
                        << exit(FatalError);
                }
                U.boundaryFieldRef()[inletI] == vector(ux, uy, uz);
            }
            else if (inletWhat == "inlet-pressure")
            {
                double pk = 0;
                if (!(command >> pk) || !std::isfinite(pk))
                {
                    FatalErrorInFunction
                        << "'inlet-pressure' needs a finite number"
                        << exit(FatalError);
                }
                if (!isA<fixedValueFvPatchScalarField>(p_rgh.boundaryField()[inletI]))
                {
                    FatalErrorInFunction
                        << "'inlet-pressure' but the inlet's p_rgh is "
                        << p_rgh.boundaryField()[inletI].type()
                        << " (the case was generated for another inlet mode)"
                        << exit(FatalError);
                }
                p_rgh.boundaryFieldRef()[inletI] == pk;
            }
            else
            {
                FatalErrorInFunction
                    << "unknown inlet condition '" << inletWhat.c_str()
                    << "' (expected inlet-velocity or inlet-pressure)"
                    << exit(FatalError);
            }
        }

        runTime.setDeltaT(dt, false);
        ++runTime;
        tell("want " + runTime.timeName());

        const std::string go = readCommand();
        if (go != "go")
        {
            FatalErrorInFunction
                << "expected 'go', got '" << go.c_str() << "'"
                << exit(FatalError);
        }

        #include "readCouplingFields.H"

        #include "UEqn.H"

        label pressureIterations = 0;
        while (piso.correct())
        {
            #include "pEqn.H"
        }

        #include "writeExchange.H"

        std::ostringstream done;
        done.precision(17);
        done<< "done " << runTime.timeName() << ' ' << inflow << ' '
            << outflow << ' ' << continuityError << ' '
            << pressureIterations;
        tell(done.str());

        // Purge exchange folders beyond the last few.
        if (!runTime.writeTime())
        {
            exchangeTimes.push_back(runTime.timePath());
            while (label(exchangeTimes.size()) > keepTimes)
            {
                rmDir(exchangeTimes.front());
                exchangeTimes.pop_front();
            }
        }
    }

    Info<< "End" << nl << endl;
    return 0;
}
