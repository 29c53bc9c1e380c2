//! The finite-element drill string (paper section III).
