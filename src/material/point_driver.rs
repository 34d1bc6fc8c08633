//! Single material point driver (no SPH): drive a strain path, get the stress path.
//! PLACEHOLDER: being written (issue 3).
