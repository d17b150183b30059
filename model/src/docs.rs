//! One line of documentation and the unit of every configuration key: the single source for
//! `quadform config show`, the FMU's variable descriptions and units, and the README.

use crate::channel::Channel;
use crate::names::Named;

/// Documentation of one key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KeyDoc {
    /// What it is, with its default range where useful.
    pub text: &'static str,
    /// SI unit as FMI writes it ("" when dimensionless or not a number).
    pub unit: &'static str,
}

/// (pattern, unit, text). `<ch>` stands for a channel name; `[]` for an array index. A unit
/// `a|b` depends on the channel: `a` for the position channels (x, y, z), `b` for the attitude
/// channels (roll, pitch, yaw).
const DOCS: &[(&str, &str, &str)] = &[
    ("seed", "", "seed of every random process; each process draws from its own stream"),
    ("duration", "s", "simulated time"),
    ("controller", "", "law on every channel: fuzzy (Mamdani gain-scheduled PID) or pid"),
    ("ki_law", "", "fuzzy integral-gain law: paper (the published law, Ki = a Kp^2/Kd) or zti (Ki = Kp^2/(a Kd))"),
    ("sim.dt", "s", "physics step of the fixed-step RK4"),
    ("plant.model", "", "equations of motion: paper (the published equations, Euler rates standing in for body rates) or full (Newton-Euler)"),
    ("plant.m", "kg", "mass"),
    ("plant.l", "m", "arm length, centre of mass to rotor axis"),
    ("plant.g", "m/s2", "gravitational acceleration"),
    ("plant.i_m", "kg.m2", "rotor inertia"),
    ("plant.k", "N.s2", "thrust coefficient"),
    ("plant.b", "N.m.s2", "rotor drag-torque coefficient"),
    ("plant.ixx", "kg.m2", "body inertia about x"),
    ("plant.iyy", "kg.m2", "body inertia about y"),
    ("plant.izz", "kg.m2", "body inertia about z"),
    ("plant.ax", "kg/s", "translational drag along world x (on air-relative velocity)"),
    ("plant.ay", "kg/s", "translational drag along world y"),
    ("plant.az", "kg/s", "translational drag along world z"),
    ("plant.a_roll", "N.m.s/rad", "rotational drag on roll"),
    ("plant.a_pitch", "N.m.s/rad", "rotational drag on pitch"),
    ("plant.a_yaw", "N.m.s/rad", "rotational drag on yaw"),
    ("plant.w_min", "rad/s", "lowest motor speed"),
    ("plant.w_max", "rad/s", "highest motor speed"),
    ("plant.tau_m", "s", "first-order motor time constant (0 = speeds follow the command)"),
    ("ctrl.period", "s", "control period, an integer multiple of sim.dt"),
    ("ctrl.max_tilt", "rad", "clamp on the desired roll and pitch"),
    ("ctrl.channel.<ch>", "", "law override for this channel (pid or fuzzy)"),
    ("alloc.method", "", "motor allocation: qp (weighted least squares, yaw gives way first) or inverse (clipped)"),
    ("pid.<ch>.kp", "1/s2", "PID proportional gain (m/s2 per m, or rad/s2 per rad)"),
    ("pid.<ch>.ki", "1/s3", "PID integral gain (m/s2 per m.s, or rad/s2 per rad.s)"),
    ("pid.<ch>.kd", "1/s", "PID derivative gain (m/s2 per m/s, or rad/s2 per rad/s)"),
    ("pid.<ch>.u_min", "m/s2|rad/s2", "lower clamp of the channel output (m/s2 or rad/s2), PID and fuzzy"),
    ("pid.<ch>.u_max", "m/s2|rad/s2", "upper clamp of the channel output (m/s2 or rad/s2), PID and fuzzy"),
    ("pid.<ch>.i_max", "m.s|rad.s", "integrator bound |I| <= i_max (m.s or rad.s), PID and fuzzy"),
    ("pid.<ch>.tf", "s", "derivative filter time constant, PID and fuzzy"),
    ("fuzzy.<ch>.kp_min", "1/s2", "lower bound of the scheduled Kp"),
    ("fuzzy.<ch>.kp_max", "1/s2", "upper bound of the scheduled Kp"),
    ("fuzzy.<ch>.kd_min", "1/s", "lower bound of the scheduled Kd"),
    ("fuzzy.<ch>.kd_max", "1/s", "upper bound of the scheduled Kd"),
    ("fuzzy.<ch>.alpha_min", "", "lower bound of alpha (Ki = alpha Kp^2 / Kd)"),
    ("fuzzy.<ch>.alpha_max", "", "upper bound of alpha; below 0.5 kd_min^2/kp_max (stability)"),
    ("fuzzy.<ch>.e_max", "m|rad", "error mapped to the edge of the input universe, e_n = 2 e / e_max (m or rad)"),
    ("fuzzy.<ch>.de_max", "m/s|rad/s", "error rate mapped to the edge, de_n = 2 D / de_max (m/s or rad/s)"),
    ("fuzzy.<ch>.e_mf.centers", "", "centers of the error input's NL..PL terms on [-2, 2]"),
    ("fuzzy.<ch>.e_mf.width", "", "width scale of the error input's terms (1 = meet at the neighbours)"),
    ("fuzzy.<ch>.e_mf.overlap", "", "overlap ratio of the error input's terms in (0, 1] (1 = triangles)"),
    ("fuzzy.<ch>.e_mf.shift", "", "shift of the error input's inner centers, in half minimal gaps"),
    ("fuzzy.<ch>.de_mf.centers", "", "centers of the error-rate input's NL..PL terms on [-2, 2]"),
    ("fuzzy.<ch>.de_mf.width", "", "width scale of the error-rate input's terms"),
    ("fuzzy.<ch>.de_mf.overlap", "", "overlap ratio of the error-rate input's terms in (0, 1]"),
    ("fuzzy.<ch>.de_mf.shift", "", "shift of the error-rate input's inner centers"),
    ("fuzzy.<ch>.out_mf.kp", "", "centers of kp's output terms NL..PL on [-3, 3] (default -2..2; feet at the neighbours)"),
    ("fuzzy.<ch>.out_mf.kd", "", "centers of kd's output terms NL..PL on [-3, 3]"),
    ("fuzzy.<ch>.out_mf.alpha", "", "centers of alpha's output terms NL..PL on [-3, 3]"),
    ("fuzzy.<ch>.rules.kp", "", "rule table for kp: rows = de label NL..PL, columns = e label"),
    ("fuzzy.<ch>.rules.kd", "", "rule table for kd"),
    ("fuzzy.<ch>.rules.alpha", "", "rule table for alpha"),
    ("formation.shape", "", "triangle (3 vehicles), line, v or custom (formation.offsets)"),
    ("formation.vehicles", "", "number of vehicles including the leader"),
    ("formation.d", "m", "side length / spacing"),
    ("formation.follow", "", "followers track the leader's measured state (paper) or its reference"),
    ("formation.offsets", "m", "offsets [x, y, z] in the leader's yaw frame for shape = custom"),
    ("formation.near_miss_distance", "m", "pair distance below which vehicles count as a near miss"),
    ("formation.link.delay", "s", "leader-to-follower transport delay, a multiple of ctrl.period (0 = none)"),
    ("formation.link.period", "s", "leader sending period, a multiple of ctrl.period (0 = every control update)"),
    ("formation.link.loss", "", "long-run fraction of leader packets a follower loses, in [0, 1)"),
    ("formation.link.burst", "", "mean loss-burst length in packets (0 = independent losses, else >= 1)"),
    ("reference.kind", "", "leader reference: step, waypoints, circle or external (FMU inputs)"),
    ("reference.step", "", "step target [x, y, z, yaw] (m, m, m, rad)"),
    ("reference.waypoints", "", "rows [t, x, y, z, yaw] (s, m, m, m, rad), piecewise constant"),
    ("reference.radius", "m", "circle radius"),
    ("reference.period", "s", "circle period"),
    ("reference.altitude", "m", "circle altitude"),
    ("reference.climb_time", "s", "smooth climb before the circle"),
    ("disturbance.kind", "", "nominal, noise (sensor + force noise), wind (noise + wind, turbulence, gust) or wind-strong"),
    ("disturbance.noise_scale", "", "multiplies every noise sigma (sensor and force/torque, not the wind)"),
    ("disturbance.sensor.position", "m", "sensor noise sigma on position, sampled at the control rate"),
    ("disturbance.sensor.angles", "rad", "sensor noise sigma on the Euler angles"),
    ("disturbance.sensor.velocity", "m/s", "sensor noise sigma on velocity"),
    ("disturbance.sensor.rates", "rad/s", "sensor noise sigma on the Euler rates"),
    ("disturbance.force.sigma_force", "N", "stationary sigma of the external force per world axis"),
    ("disturbance.force.sigma_torque", "N.m", "stationary sigma of the external torque per body axis"),
    ("disturbance.force.cutoff", "Hz", "cut-off of the first-order low-pass shaping the force and torque noise"),
    ("disturbance.wind.w20", "m/s", "mean wind at 20 ft (absent: 4 for wind, 7.7 for wind-strong)"),
    ("disturbance.wind.direction_from", "rad", "azimuth the mean wind blows from, from +x toward +y"),
    ("disturbance.wind.turbulence", "", "Dryden turbulence (MIL-F-8785C, low altitude) on or off"),
    ("disturbance.wind.gust.enabled", "", "1-cos gust on or off"),
    ("disturbance.wind.gust.amplitude", "m/s", "gust peak speed"),
    ("disturbance.wind.gust.direction", "", "gust direction (normalised when used)"),
    ("disturbance.wind.gust.start", "s", "gust start time"),
    ("disturbance.wind.gust.rise", "s", "gust rise time"),
    ("disturbance.wind.gust.hold", "s", "gust hold time at the peak"),
    ("disturbance.wind.gust.fall", "s", "gust fall time"),
];

/// Replaces a channel segment with `<ch>` and drops array indices.
fn normalise(key: &str) -> String {
    let key = match key.find('[') {
        Some(i) => &key[..i],
        None => key,
    };
    key.split('.')
        .map(|seg| {
            if Channel::from_name(seg).is_some() {
                "<ch>"
            } else {
                seg
            }
        })
        .collect::<Vec<_>>()
        .join(".")
}

/// The documentation of a dotted key, if it has one; a channel-dependent unit is resolved
/// for the key's channel.
pub fn describe(key: &str) -> Option<KeyDoc> {
    let norm = normalise(key);
    let attitude = key
        .split('.')
        .filter_map(Channel::from_name)
        .any(|c| matches!(c, Channel::Roll | Channel::Pitch | Channel::Yaw));
    DOCS.iter()
        .find(|(p, _, _)| *p == norm)
        .map(|&(_, unit, text)| {
            let unit = match unit.split_once('|') {
                Some((position, angle)) => {
                    if attitude {
                        angle
                    } else {
                        position
                    }
                }
                None => unit,
            };
            KeyDoc { text, unit }
        })
}

/// TOML text with a `# doc (unit)` comment above every documented key.
pub fn commented(toml_text: &str) -> String {
    let mut out = String::new();
    let mut table = String::new();
    for line in toml_text.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') && !trimmed.contains('=') {
            table = trimmed.trim_matches(|c| c == '[' || c == ']').to_string();
            out.push('\n');
        } else if let Some((k, _)) = trimmed.split_once(" = ") {
            let key = if table.is_empty() {
                k.trim().to_string()
            } else {
                format!("{table}.{}", k.trim())
            };
            if let Some(doc) = describe(&key) {
                if doc.unit.is_empty() {
                    out.push_str(&format!("# {}\n", doc.text));
                } else {
                    out.push_str(&format!("# {} ({})\n", doc.text, doc.unit));
                }
            }
            if let Some(a) = crate::alias::alias_of(&key) {
                out.push_str(&format!(
                    "# range {} to {} deg; the old key {} (in deg) also reads\n",
                    a.range.lo_deg, a.range.hi_deg, a.name
                ));
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: dimensional analysis of the channel law u = Kp e + Ki I + Kd D, with u an
    /// acceleration (m/s2 on the position channels, rad/s2 on the attitude channels), e in m or
    /// rad, I = sum of Ts e in m.s or rad.s, D in m/s or rad/s; Ki = alpha Kp^2 / Kd makes alpha
    /// dimensionless.
    #[test]
    fn gains_and_ranges_carry_the_units_of_their_channel() {
        let unit = |k: &str| describe(k).unwrap_or_else(|| panic!("{k}")).unit;
        for ch in ["x", "y", "z", "roll", "pitch", "yaw"] {
            let angle = matches!(ch, "roll" | "pitch" | "yaw");
            let (len, rate, acc, int) = if angle {
                ("rad", "rad/s", "rad/s2", "rad.s")
            } else {
                ("m", "m/s", "m/s2", "m.s")
            };
            assert_eq!(unit(&format!("pid.{ch}.kp")), "1/s2");
            assert_eq!(unit(&format!("pid.{ch}.ki")), "1/s3");
            assert_eq!(unit(&format!("pid.{ch}.kd")), "1/s");
            assert_eq!(unit(&format!("pid.{ch}.u_min")), acc);
            assert_eq!(unit(&format!("pid.{ch}.u_max")), acc);
            assert_eq!(unit(&format!("pid.{ch}.i_max")), int);
            assert_eq!(unit(&format!("fuzzy.{ch}.kp_min")), "1/s2");
            assert_eq!(unit(&format!("fuzzy.{ch}.kd_max")), "1/s");
            assert_eq!(unit(&format!("fuzzy.{ch}.alpha_max")), "");
            assert_eq!(unit(&format!("fuzzy.{ch}.e_max")), len);
            assert_eq!(unit(&format!("fuzzy.{ch}.de_max")), rate);
        }
        // No unit is left unresolved.
        for (pattern, _, _) in DOCS {
            let key = pattern.replace("<ch>", "roll");
            assert!(!unit(&key).contains('|'), "{key}");
        }
    }
}
