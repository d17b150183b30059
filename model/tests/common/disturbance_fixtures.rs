//! Fixtures and statistics shared by the disturbance tests.
#![allow(dead_code)] // each test binary uses a part

use quadform_model::disturbance::{DisturbanceConfig, DisturbanceKind};

/// The wind case with the given parts switched on.
pub fn wind_case(w20: Option<f64>, turbulence: bool, gust: bool) -> DisturbanceConfig {
    let mut cfg = DisturbanceConfig::preset(DisturbanceKind::Wind);
    cfg.wind.w20 = w20;
    cfg.wind.turbulence = turbulence;
    cfg.wind.gust.enabled = gust;
    cfg
}

/// Sample correlation coefficient of two equally long series.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Root mean square.
pub fn rms(xs: &[f64]) -> f64 {
    (xs.iter().map(|x| x * x).sum::<f64>() / xs.len() as f64).sqrt()
}
