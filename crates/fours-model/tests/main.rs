//! The crate's single integration-test binary: numbers from the thesis, checked against the
//! model. Every file directly in tests/ is its own binary, so the modules live in thesis/.

mod thesis;
