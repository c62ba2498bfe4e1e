//! One module per subcommand.
pub mod bench;
pub mod check;
pub mod compare;
pub mod generate;
pub mod run;
pub mod validate;
