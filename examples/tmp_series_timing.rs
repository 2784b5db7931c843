use spindle::series::Dual;
use spindle::series::expand;
fn main() {
    let n = 2000;
    for order in [1usize, 3, 5, 7] {
        let t = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            let seed = |v: f64, k: usize| Dual::<4>::variable(v, k);
            let e = expand(
                seed(1.3 + i as f64 * 1e-9, 0),
                seed(2.5, 1),
                seed(8.0, 2),
                seed(-20.0, 3),
                0.0,
                order,
            );
            acc += e.psi.eval(0.003).re;
        }
        let dual = t.elapsed() / n;
        let t = std::time::Instant::now();
        for i in 0..n {
            let e = expand(1.3 + i as f64 * 1e-9, 2.5, 8.0, -20.0, 0.0, order);
            acc += e.psi.eval(0.003);
        }
        println!(
            "order {order}: dual {:?} f64 {:?} ({acc})",
            dual,
            t.elapsed() / n
        );
    }
}
