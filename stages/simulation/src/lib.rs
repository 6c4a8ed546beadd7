//! springwing-simulation
pub mod ode;
