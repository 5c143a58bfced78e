//! aneumesh library (being built).
