//! Two mass–spring–dampers side by side, each with its own actuator, bounds, weights and soft
//! stroke bound, written as specs: the pair as one plant of two inputs, and each mass alone —
//! so that the two-input QP is the two one-input QPs side by side and its optimum is theirs.

/// One mass–spring–damper `m ẍ = −k x − c ẋ + u + c w` as TOML lines for states `s`, `v`.
pub struct Mass {
    pub m: f64,
    pub k: f64,
    pub c: f64,
    pub u_max: f64,
    pub qu: f64,
    pub qdu: f64,
    pub stroke_max: f64,
}

pub const LEFT: Mass = Mass {
    m: 10.0,
    k: 1000.0,
    c: 20.0,
    u_max: 50.0,
    qu: 1e-3,
    qdu: 1e-3,
    stroke_max: 0.02,
};
pub const RIGHT: Mass = Mass {
    m: 25.0,
    k: 1600.0,
    c: 60.0,
    u_max: 80.0,
    qu: 3e-3,
    qdu: 2e-3,
    stroke_max: 0.03,
};

/// What differs between the specs' common parts: the cost outputs and weights, the bounds,
/// the output constraints, and `[controllers.tsfo_mpc]` with its T–S layer.
struct Tail<'a> {
    outputs: &'a str,
    q: &'a str,
    qu: &'a str,
    qdu: &'a str,
    u_max: &'a str,
    constraints: &'a str,
    tsfo: &'a str,
}

/// The common part of every spec: sampling, horizons, controllers, a scenario, precision.
fn tail(t: &Tail, precision: &str) -> String {
    let Tail {
        outputs,
        q,
        qu,
        qdu,
        u_max,
        constraints,
        tsfo,
    } = t;
    format!(
        r#"
[sampling]
period = 0.005
discretization = "zoh"

[mpc]
prediction_horizon = 15
control_horizon = 3

[mpc.cost]
outputs = {outputs}
q = {q}
qu = {qu}
qdu = {qdu}

[mpc.constraints]
input_max = {u_max}
{constraints}
[controllers]
[controllers.lqr]
q = {q}
r = 1e-4
[controllers.mpc]
{tsfo}
[codegen]
precision = "{precision}"

[simulation]
plant_step = 0.001
[[simulation.scenario]]
name = "push"
disturbance = "step"
amplitude = 0.1
duration = 0.5
"#
    )
}

fn constraint(signal: &str, max: f64) -> String {
    format!(
        "[[mpc.constraints.output]]\nsignal = \"{signal}\"\nmax = {max}\nsoft = {{ linear = 10.0, quadratic = 100.0 }}\n"
    )
}

/// `[controllers.tsfo_mpc]` and the T–S layer of one mass (rows: its stroke, columns: its
/// velocity), scheduling its velocity weight `q1` and its input weight `qu_name`.
fn fuzzy(stroke: &str, velocity: &str, qu_name: &str) -> String {
    format!(
        r#"[controllers.tsfo_mpc]
alpha1 = 0.9
alpha2 = 0.8
[fuzzy]
rows = {{ signal = "{stroke}", min = -0.02, max = 0.02, sets = 3 }}
columns = {{ signal = "{velocity}", min = -1.0, max = 1.0, sets = 3 }}
[[fuzzy.table]]
weight = "q1"
gain = 2.0
values = [[1.0, 0.5, 1.0], [0.5, 0.25, 0.5], [1.0, 0.5, 1.0]]
[[fuzzy.table]]
weight = "{qu_name}"
gain = 4e-3
values = [[0.2, 0.5, 0.2], [0.5, 1.0, 0.5], [0.2, 0.5, 0.2]]
"#
    )
}

/// The same fractional orders with the weights fixed.
const FIXED_TSFO: &str = "[controllers.tsfo_mpc]\nalpha1 = 0.9\nalpha2 = 0.8\nfuzzy = false\n";

/// One mass alone called `name`: states `s`, `v`, input `u`; T–S scheduled when `scheduled`.
pub fn single(name: &str, mass: &Mass, scheduled: bool, precision: &str) -> String {
    let Mass { m, k, c, .. } = mass;
    let tsfo = if scheduled {
        fuzzy("s", "v", "qu")
    } else {
        FIXED_TSFO.to_string()
    };
    format!(
        r#"name = "{name}"
[plant]
kind = "state_space"
states = ["s", "v"]
outputs = ["s", "v"]
a = [[0.0, 1.0], [{a1}, {a2}]]
b = [0.0, {b}]
f = [0.0, {f}]
c = [[1.0, 0.0], [0.0, 1.0]]
{tail}"#,
        a1 = -k / m,
        a2 = -c / m,
        b = 1.0 / m,
        f = c / m,
        tail = tail(
            &Tail {
                outputs: "[\"v\", \"s\"]",
                q: "[1.0, 10.0]",
                qu: &mass.qu.to_string(),
                qdu: &mass.qdu.to_string(),
                u_max: &mass.u_max.to_string(),
                constraints: &constraint("s", mass.stroke_max),
                tsfo: &tsfo,
            },
            precision
        )
    )
}

/// Both masses called `name`: states `s1, v1, s2, v2`, inputs `left`, `right` (B block
/// diagonal); the T–S layer schedules the left mass's weights as `left`'s own does.
pub fn pair(name: &str, precision: &str) -> String {
    let (l, r) = (&LEFT, &RIGHT);
    format!(
        r#"name = "{name}"
[plant]
kind = "state_space"
states = ["s1", "v1", "s2", "v2"]
input = ["left", "right"]
input_unit = "N"
outputs = ["s1", "v1", "s2", "v2"]
a = [
    [0.0, 1.0, 0.0, 0.0],
    [{la1}, {la2}, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, {ra1}, {ra2}],
]
b = [[0.0, 0.0], [{lb}, 0.0], [0.0, 0.0], [0.0, {rb}]]
f = [0.0, {lf}, 0.0, {rf}]
c = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
{tail}"#,
        la1 = -l.k / l.m,
        la2 = -l.c / l.m,
        ra1 = -r.k / r.m,
        ra2 = -r.c / r.m,
        lb = 1.0 / l.m,
        rb = 1.0 / r.m,
        lf = l.c / l.m,
        rf = r.c / r.m,
        tail = tail(
            &Tail {
                outputs: "[\"v1\", \"s1\", \"v2\", \"s2\"]",
                q: "[1.0, 10.0, 1.0, 10.0]",
                qu: &format!("{{ left = {}, right = {} }}", l.qu, r.qu),
                qdu: &format!("[{}, {}]", l.qdu, r.qdu),
                u_max: &format!("[{}, {}]", l.u_max, r.u_max),
                constraints: &format!(
                    "{}{}",
                    constraint("s1", l.stroke_max),
                    constraint("s2", r.stroke_max)
                ),
                tsfo: &fuzzy("s1", "v1", "qu_left"),
            },
            precision
        )
    )
}
