//! springwing-simulation
pub mod ode;
pub mod oscillator;
