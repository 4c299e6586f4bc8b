//! Beam kernel tests: curved (exact and thin) and straight cantilevers.
mod common;
mod curved_field;
mod curved_oracle;
mod curved_tip;
mod oracle;
mod straight;
mod validation;
