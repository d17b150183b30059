//! "No heap allocation per step" (design §4, §14): a counting global allocator
//! (common/alloc_counter.rs, per thread) around `Simulation::step_to` in the closed loop.
//!
//! Oracle: the allocator's own count of this thread's heap allocations, compared with zero on
//! the unsaturated path and, on the saturated path, with the number of QP solves (read from
//! each vehicle's allocation report after every control update) times the per-solve
//! allocation that design §4 documents inside clarabel.

use quadform_model::control::ControllerKind::{self, Fuzzy, Pid};
use quadform_model::disturbance::DisturbanceKind::{self, Noise, Nominal, Wind};
use quadform_model::{Scenario, Simulation};

mod common {
    pub mod alloc_counter;
}
use common::alloc_counter::{counting, Count};

/// Heap allocations per QP solve: clarabel's `solve` rebuilds one timer map (~400 B) each time.
/// (The first solve of a fresh allocator makes two: the windows below start after every
/// vehicle has solved once.) When a clarabel version or a change of ours removes it, this
/// test fails with a count of 0 and the constant should become 0.
const ALLOCATIONS_PER_QP_SOLVE: u64 = 1;

fn scenario(controller: ControllerKind, disturbance: DisturbanceKind, duration: f64) -> Scenario {
    let mut s = Scenario {
        controller,
        duration,
        ..Scenario::default()
    };
    s.disturbance.kind = disturbance;
    s
}

/// What a window of control periods did.
#[derive(Debug, Default)]
struct Window {
    count: Count,
    /// Control updates (per vehicle) that took the QP path.
    qp_solves: u64,
    /// Control periods stepped.
    periods: u64,
}

/// Steps `sim` one control period per `step_to` call until `t_end`, so every call ends with
/// exactly one control update, whose allocation report is read. `solved[i]` records whether
/// vehicle i's allocator has solved a QP so far.
fn window(sim: &mut Simulation, t_end: f64, solved: &mut [bool]) -> Window {
    let period = sim.scenario().ctrl.period;
    let n = sim.vehicles();
    let mut w = Window::default();
    let mut k = (sim.time() / period).round() as u64;
    let ((), count) = counting(|| {
        while (k as f64) * period < t_end - 1e-9 {
            k += 1;
            sim.step_to(k as f64 * period)
                .expect("the run stays finite");
            w.periods += 1;
            for (i, s) in solved.iter_mut().enumerate().take(n) {
                let used = sim.vehicle(i).control.output.allocation.used_qp;
                w.qp_solves += u64::from(used);
                *s |= used;
            }
        }
    });
    w.count = count;
    w
}

#[test]
fn unsaturated_closed_loop_steps_do_not_allocate() {
    // From right after construction through lift-off, the step transient and (wind) the gust at
    // 20–24 s: 12 500 control periods, 25 000 physics steps of three vehicles per case.
    for dist in [Nominal, Noise, Wind] {
        for ctrl in [Pid, Fuzzy] {
            let s = scenario(ctrl, dist, 25.0);
            let mut sim = Simulation::new(&s).unwrap();
            let mut solved = vec![false; sim.vehicles()];
            let w = window(&mut sim, 25.0, &mut solved);
            eprintln!("{ctrl}/{dist}: {w:?}");
            assert_eq!(w.periods, 12_500);
            // The defaults never leave the motor box: every update took the inverse.
            assert_eq!(
                w.qp_solves, 0,
                "{ctrl}/{dist}: the window must be unsaturated"
            );
            assert_eq!(
                w.count,
                Count::default(),
                "{ctrl}/{dist}: allocations in step_to"
            );
        }
    }
}

#[test]
fn off_grid_steps_do_not_allocate() {
    // Communication steps that are not multiples of sim.dt (an FMU master's 2.5 ms): step_to
    // takes shortened steps and realigns, still without allocating.
    for ctrl in [Pid, Fuzzy] {
        let s = scenario(ctrl, Wind, 5.0);
        let mut sim = Simulation::new(&s).unwrap();
        sim.step_to(0.5).unwrap();
        let ((), count) = counting(|| {
            for k in 1..=1000 {
                sim.step_to(0.5 + k as f64 * 2.5e-3).unwrap();
            }
        });
        assert_eq!(
            count,
            Count::default(),
            "{ctrl}: allocations in off-grid step_to"
        );
        assert!((sim.time() - 3.0).abs() < 1e-12);
    }
}

#[test]
fn saturated_steps_allocate_only_inside_the_qp() {
    // Motors limited to 700 rad/s (thrust-to-weight 1.27 instead of 2.6) in the wind case: the
    // unclipped inverse leaves the box at hundreds of updates per second, so the QP path runs
    // all the time. After a 1 s warm-up in which every vehicle's allocator has solved, the
    // only allocations of a 2 s window are the documented ones inside clarabel.
    for ctrl in [Pid, Fuzzy] {
        let mut s = scenario(ctrl, Wind, 3.0);
        s.plant.w_max = 700.0;
        let mut sim = Simulation::new(&s).unwrap();
        let mut solved = vec![false; sim.vehicles()];
        window(&mut sim, 1.0, &mut solved);
        assert!(
            solved.iter().all(|&v| v),
            "{ctrl}: warm-up must solve on every vehicle"
        );
        let w = window(&mut sim, 3.0, &mut solved);
        eprintln!(
            "{ctrl}/wind, w_max 700: {w:?}, {:.0} B per solve",
            w.count.bytes as f64 / w.qp_solves as f64
        );
        assert!(
            w.qp_solves > 500,
            "{ctrl}: the window must be saturated: {w:?}"
        );
        assert_eq!(
            w.count.allocations,
            ALLOCATIONS_PER_QP_SOLVE * w.qp_solves,
            "{ctrl}: allocations vs QP solves"
        );
        // Small: ~400 B each (design §4); the bound only catches a per-step buffer sneaking in.
        assert!(w.count.bytes <= 512 * w.qp_solves, "{ctrl}: {w:?}");
    }
}
