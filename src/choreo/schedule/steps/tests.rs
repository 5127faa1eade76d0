//! Tests of laying steps.
