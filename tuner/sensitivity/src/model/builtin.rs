//! The built-in job (design §12, §13): the input MFs of the `paper` preset per channel group.

use quadform_model::Named;

use crate::error::Result;
use crate::job::Job;
use crate::methods::Method;

/// Factor ranges of the built-in job: (parameter, name suffix, lo, hi, paper value).
const MF_FACTORS: [(&str, &str, f64, f64, f64); 3] = [
    ("center_shift", "shift", -1.0, 1.0, 0.0),
    ("width_scale", "width", 0.5, 1.5, 1.0),
    ("overlap_ratio", "overlap", 0.2, 1.0, 1.0),
];
/// Channel groups of the built-in job: (name suffix, channels).
const GROUPS: [(&str, &str); 3] = [
    ("xy", "\"x\", \"y\""),
    ("z", "\"z\""),
    ("att", "\"roll\", \"pitch\", \"yaw\""),
];

/// The built-in job as TOML: the input MFs of the `paper` preset per channel group — center
/// shift s ∈ [−1, 1], width scale w ∈ [0.5, 1.5], overlap ratio o ∈ [0.2, 1] for xy, z and
/// attitude (9 factors; each moves the e and ė terms of every channel of its group; every point
/// of these ranges is valid) — on the nominal, noise and wind cases, seeds 1 and 2, 30 s per
/// run, outputs `rmse.mean` and `rmse.<case>`. The method's settings are its own
/// ([`Method::builtin_settings`]): Morris r = 20, p = 4 (200 rows); Sobol N = 64 (704 rows);
/// one-at-a-time 5 levels around the paper point (s, w, o) = (0, 1, 1).
pub fn default_job_toml(method: Method) -> String {
    let mut s = String::from(
        "# Built-in sensitivity job: the input membership functions of the `paper` preset.\n",
    );
    s.push_str(&format!("method = \"{}\"\nseed = 1\n", method.name()));
    let paper: Vec<f64> = GROUPS
        .iter()
        .flat_map(|_| MF_FACTORS.iter().map(|f| f.4))
        .collect();
    s.push_str(&method.builtin_settings(&paper));
    s.push_str(
        "outputs = [\"rmse.mean\", \"rmse.nominal\", \"rmse.noise\", \"rmse.wind\"]\n\n\
         [target.model]\npreset = \"paper\"\nscenarios = [\"nominal\", \"noise\", \"wind\"]\n\
         seeds = [1, 2]\nduration = 30.0\n",
    );
    for (group, channels) in GROUPS {
        for (parameter, suffix, lo, hi, _) in MF_FACTORS {
            s.push_str(&format!(
                "\n[[factors]]\nname = \"{suffix}_{group}\"\nlo = {lo:?}\nhi = {hi:?}\n\
                 [[target.model.factors]]\nfactor = \"{suffix}_{group}\"\n\
                 parameter = \"{parameter}\"\nchannels = [{channels}]\n"
            ));
        }
    }
    s
}

/// The built-in job for `method` ([`default_job_toml`], parsed and checked).
pub fn default_job(method: Method) -> Result<Job> {
    Job::from_toml(&default_job_toml(method))
}
