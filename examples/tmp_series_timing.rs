use spindle::model::Parameters;
use spindle::series::{pole_start, pole_start_value, OffsetRule};
fn main() {
    let p = Parameters { eta: 2.5, sigma: 8.0, pressure: -20.0, c0: 0.0 };
    let rule = OffsetRule { series_order: 7, tolerance: 1e-12, fixed: None, s_min: 1e-6, s_max: 0.1 };
    let n = 2000;
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for i in 0..n { let st = pole_start(1.3 + i as f64 * 1e-9, &p, &rule); acc += st.state[0] + st.s0; }
    println!("dual: {:?} per call ({acc})", t.elapsed() / n);
    let t = std::time::Instant::now();
    for i in 0..n { let st = pole_start_value(1.3 + i as f64 * 1e-9, &p, &rule); acc += st.1[0]; }
    println!("f64: {:?} per call ({acc})", t.elapsed() / n);
    let st = pole_start(1.3, &p, &rule); println!("s0 = {}", st.s0);
}
