//! Formatting shared by the methods' reports: numbers in tables, factor rankings, plot grids.

/// Indices sorted by value, largest first (NaN last; ties keep factor order).
pub fn ranking(values: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| {
        let (x, y) = (values[a], values[b]);
        match (x.is_nan(), y.is_nan()) {
            (true, true) => std::cmp::Ordering::Equal,
            (true, false) => std::cmp::Ordering::Greater,
            (false, true) => std::cmp::Ordering::Less,
            (false, false) => y.total_cmp(&x),
        }
    });
    idx
}

/// A number with 4 significant digits (scientific outside [1e-3, 1e5)); `n/a` for NaN.
pub fn num(x: f64) -> String {
    if x.is_nan() {
        return "n/a".to_string();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// Columns and canvas size (px) of a grid of `panels` panels of `w` × `h` px, at most `cols`
/// wide, with 40 px for the title.
pub fn grid_layout(panels: usize, cols: usize, w: u32, h: u32) -> (usize, (u32, u32)) {
    let cols = cols.min(panels).max(1);
    let rows = panels.div_ceil(cols).max(1);
    (cols, (w * cols as u32, h * rows as u32 + 40))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(num(0.31391), "0.3139");
        assert_eq!(num(12.3456), "12.35");
        assert_eq!(num(-0.00123442), "-0.001234");
        assert_eq!(num(1.5e-6), "1.500e-6");
        assert_eq!(num(f64::NAN), "n/a");
        assert_eq!(ranking(&[0.1, f64::NAN, 0.5, 0.1]), vec![2, 0, 3, 1]);
    }

    #[test]
    fn grids_wrap_at_the_column_limit() {
        assert_eq!(grid_layout(4, 2, 760, 600), (2, (1520, 1240)));
        assert_eq!(grid_layout(1, 3, 520, 380), (1, (520, 420)));
        assert_eq!(grid_layout(0, 2, 100, 100), (1, (100, 140)));
    }
}
