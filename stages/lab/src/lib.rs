//! springwing-lab
