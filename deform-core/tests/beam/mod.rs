//! Beam kernel tests: curved (exact and thin) and straight cantilevers.
