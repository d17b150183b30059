//! The paper's published figures (design §9: Tables 3–10), fuzzy / PID.

/// Formation-averaged z step metrics: rise (s), settling (s), overshoot (%), SSE (m).
#[derive(Debug, Clone, Copy)]
pub struct ZStep {
    pub rise_time: f64,
    pub settling_time: f64,
    pub overshoot_pct: f64,
    pub steady_state_error: f64,
}

/// One controller's published figures in one scenario.
#[derive(Debug, Clone, Copy)]
pub struct Published {
    pub mse: [f64; 3],
    pub rmse: [f64; 3],
    pub z_step: ZStep,
    /// UAV1 z step (Tables 3–4), published for the fuzzy controller only.
    pub uav1_z_step: Option<ZStep>,
}

/// (fuzzy, PID) for "nominal", "noise", "wind".
pub fn published(scenario: &str) -> Option<(Published, Published)> {
    let z = |r, s, o, e| ZStep {
        rise_time: r,
        settling_time: s,
        overshoot_pct: o,
        steady_state_error: e,
    };
    match scenario {
        // Table 5, Table 6, Table 3.
        "nominal" => Some((
            Published {
                mse: [0.50030, 0.287263, 0.007147],
                rmse: [0.6525, 0.4228, 0.0845],
                z_step: z(2.03, 50.01, 50.30, 0.0315),
                uav1_z_step: Some(z(12.93, 50.00, 50.30, 0.0315)),
            },
            Published {
                mse: [0.609964, 0.381490, 0.016590],
                rmse: [0.7540, 0.5171, 0.1288],
                z_step: z(3.29, 50.01, 55.74, 0.0365),
                uav1_z_step: None,
            },
        )),
        // Table 7, Table 8, Table 4.
        "noise" => Some((
            Published {
                mse: [0.256639, 0.205686, 0.153018],
                rmse: [0.4859, 0.4501, 0.3912],
                z_step: z(1.40, 50.01, 88.58, 0.4060),
                uav1_z_step: Some(z(3.59, 50.00, 88.58, 0.4060)),
            },
            Published {
                mse: [0.932266, 0.938519, 1.364383],
                rmse: [0.8894, 0.9004, 1.1681],
                z_step: z(1.62, 50.01, 227.50, 1.0272),
                uav1_z_step: None,
            },
        )),
        // Table 9, Table 10.
        "wind" => Some((
            Published {
                mse: [0.292970, 0.257515, 0.166584],
                rmse: [0.5250, 0.5053, 0.4081],
                z_step: z(1.43, 50.01, 110.55, 0.2245),
                uav1_z_step: None,
            },
            Published {
                mse: [0.911284, 1.12453, 1.331349],
                rmse: [0.9113, 1.0166, 1.1538],
                z_step: z(1.62, 50.01, 204.83, 0.7136),
                uav1_z_step: None,
            },
        )),
        _ => None,
    }
}
