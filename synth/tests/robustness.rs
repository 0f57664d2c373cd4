//! No panics on bad input: `synthesize` returns `Ok` or `Err` for mutated
//! paper specs and random state-space plants.

mod common;

use common::*;
use proptest::prelude::*;
use spec::*;

fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-1.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1e300),
        Just(1e-300),
        -1e4..1e4f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn mutated_paper_specs_never_panic(
        field in 0usize..16,
        v in any_number(),
        k in 0usize..12,
        scheme in prop_oneof![Just(FractionalScheme::Window), Just(FractionalScheme::Paper)],
    ) {
        let mut s = paper_spec();
        s.simulation.scenarios[0].duration = 0.2;
        match field {
            0 => s.plant.a[k % 4][(k / 4) % 4] = v,
            1 => s.plant.b[k % 4][0] = v,
            2 => s.plant.d[k % 4][0] = v,
            3 => s.sampling.t = v,
            4 => s.mpc.np = k,
            5 => s.mpc.nc = k,
            6 => s.mpc.cost.q[k % 3] = v,
            7 => s.mpc.cost.qu = vec![v],
            8 => s.mpc.cost.output_scale[k % 3] = v,
            9 => s.mpc.cost.input_scale = vec![v],
            10 => s.mpc.constraints.outputs[k % 2].max = v,
            11 => s.mpc.constraints.outputs[k % 2].softness = Softness::Soft { linear: v, quadratic: v },
            12 => s.controllers.tsfo_mpc = Some(MpcController { alpha1: v, alpha2: 0.5, scheme, fuzzy: true }),
            13 => s.controllers.lqr = Some(Lqr { q: vec![v; 1 + k % 4], r: vec![v] }),
            14 => s.fuzzy.as_mut().unwrap().tables[k % 4].values[k % 5].truncate(k % 5),
            _ => s.simulation.plant_step = v,
        }
        let _ = synth::synthesize(&s, "p");
    }

    #[test]
    fn random_state_space_plants_never_panic(
        n in 1usize..5,
        p in 1usize..4,
        entries in proptest::collection::vec(-50.0..50.0f64, 64),
        t in 0.001..0.2f64,
    ) {
        let mut it = entries.iter().copied().cycle();
        let mut next = || it.next().unwrap_or(0.0);
        let plant = Plant {
            kind: PlantKind::StateSpace,
            states: (0..n).map(|i| format!("x{i}")).collect(),
            inputs: vec![spec::Channel::new("u", "u", "")],
            disturbances: vec![spec::Channel::new("w", "w", "")],
            outputs: (0..p).map(|i| format!("y{i}")).collect(),
            output_units: vec![String::new(); p],
            a: (0..n).map(|_| (0..n).map(|_| next()).collect()).collect(),
            b: (0..n).map(|_| vec![next()]).collect(),
            f: (0..n).map(|_| vec![next()]).collect(),
            c: (0..p).map(|_| (0..n).map(|_| next()).collect()).collect(),
            d: (0..p).map(|_| vec![next()]).collect(),
            e: vec![vec![0.0]; p],
        };
        let mut s = paper_spec();
        s.plant = plant;
        s.sampling = Sampling { t, discretization: Discretization::Zoh };
        s.mpc.cost.outputs = vec![0];
        s.mpc.cost.q = vec![1.0];
        s.mpc.cost.output_scale = vec![1.0];
        s.mpc.constraints.outputs.truncate(1);
        s.mpc.constraints.outputs[0].output = p - 1;
        s.controllers.lqr = Some(Lqr { q: vec![1.0], r: vec![1.0] });
        s.fuzzy = None;
        s.controllers.tsfo_mpc = None;
        s.simulation.scenarios[0].duration = 0.2;
        let _ = synth::synthesize(&s, "p");
    }
}

/// Extreme plant entries and sample times end in bounded time (found by the
/// property test above: a huge sample time made the controllability test's SVD
/// loop forever).
#[test]
fn extreme_plants_end_in_bounded_time() {
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for v in [1e300, -1e300, 1e-300, 1e154, f64::MAX, 1e4, -1e4] {
            for k in 0..16 {
                let mut s = paper_spec();
                s.simulation.scenarios[0].duration = 0.2;
                s.plant.a[k % 4][k / 4] = v;
                let _ = synth::synthesize(&s, "p");
                let mut s = paper_spec();
                s.simulation.scenarios[0].duration = 0.2;
                s.plant.b[k % 4][0] = v;
                let _ = synth::synthesize(&s, "p");
            }
            let mut s = paper_spec();
            s.simulation.scenarios[0].duration = 0.2;
            s.sampling.t = v;
            let _ = synth::synthesize(&s, "p");
        }
        let _ = done_tx.send(());
    });
    let finished = done_rx.recv_timeout(std::time::Duration::from_secs(120));
    assert!(
        finished.is_ok(),
        "synthesis of an extreme plant did not end within 120 s"
    );
}
