//! Closure laws shared by every backend. Each formula lives here once.

pub mod contact;
pub mod drag;
pub mod flow_reference;
pub mod reference;
