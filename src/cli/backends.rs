//! The `--fluid` and `--particles` flags of every subcommand that takes them: the library's
//! backends as clap values, each name with its help.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use fracseal::run::{FluidBackend, ParticleBackend};

/// `--fluid NAME`.
pub fn fluid() -> impl TypedValueParser<Value = FluidBackend> {
    let help = |b| match b {
        FluidBackend::Native => "The built-in volume-averaged PISO solver",
        FluidBackend::Openfoam => "The project's fracsealFoam in OpenFOAM v1912",
    };
    PossibleValuesParser::new(FluidBackend::ALL.map(|b| PossibleValue::new(b.name()).help(help(b))))
        .map(|name| FluidBackend::from_name(&name).expect("a possible value names a backend"))
}

/// `--particles NAME`.
pub fn particles() -> impl TypedValueParser<Value = ParticleBackend> {
    let help = |b| match b {
        ParticleBackend::Native => "The built-in Hertz-Mindlin DEM",
        ParticleBackend::Liggghts => "LIGGGHTS 3.8.0 driven through its stdin",
    };
    PossibleValuesParser::new(
        ParticleBackend::ALL.map(|b| PossibleValue::new(b.name()).help(help(b))),
    )
    .map(|name| ParticleBackend::from_name(&name).expect("a possible value names a backend"))
}
