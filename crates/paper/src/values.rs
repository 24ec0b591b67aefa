//! The paper's Table III: minimum RK4 time step (s) for Example 1 with the
//! proposed formulation, by rigid-zone ratio (each end, fraction of the link
//! length) and elements per link, "obtained by trial and error".

/// (ratio, elements, dt) rows of Table III.
pub const TABLE_III: &[(f64, u32, f64)] = &[
    (0.0, 4, 2.5e-6),
    (0.0, 6, 1.0e-6),
    (0.0, 8, 5.5e-7),
    (0.0, 12, 2.5e-7),
    (0.0125, 4, 2.5e-6),
    (0.0125, 6, 1.0e-6),
    (0.0125, 8, 5.5e-7),
    (0.0125, 12, 2.5e-7),
    (0.025, 4, 2.0e-6),
    (0.025, 6, 1.0e-6),
    (0.025, 8, 5.5e-7),
    (0.025, 12, 2.0e-7),
    (0.0375, 4, 2.0e-6),
    (0.0375, 6, 9.5e-7),
    (0.0375, 8, 5.0e-7),
    (0.0375, 12, 1.5e-7),
    (0.05, 4, 2.0e-6),
    (0.05, 6, 9.0e-7),
    (0.05, 8, 4.5e-7),
    (0.05, 12, 1.5e-7),
    (0.0625, 4, 2.0e-6),
    (0.0625, 6, 8.5e-7),
    (0.0625, 8, 4.0e-7),
    (0.0625, 12, 4.0e-8),
];

/// Table III's step for a rigid ratio and element count, if the paper has it.
pub fn table3(ratio: f64, elements: u32) -> Option<f64> {
    TABLE_III
        .iter()
        .find(|(r, e, _)| (r - ratio).abs() < 1e-9 && *e == elements)
        .map(|t| t.2)
}
