//! SIL library.
