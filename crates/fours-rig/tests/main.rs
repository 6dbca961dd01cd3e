//! Integration tests of the rig model (one binary; modules in `rig/`).

mod rig;
