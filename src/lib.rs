//! patchtrace
