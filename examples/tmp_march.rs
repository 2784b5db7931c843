use spindle::model::Parameters;
use spindle::shooting::ChainSpec;
use spindle::solve::SolverSettings;
fn main() {
    let p = Parameters {
        eta: 21.9499566329,
        sigma: 215.5892694303,
        pressure: -412.9,
        c0: 0.0,
    };
    let set = SolverSettings {
        segments: 8,
        ..Default::default()
    };
    let bp: Vec<f64> = (0..=8).map(|i| i as f64 / 16.0).collect();
    let (off, int) = (set.offset(), set.integrator());
    for a in [-11.8536300743, -11.85363, -11.8536] {
        let spec = ChainSpec {
            pole: "north",
            slope: a,
            params: &p,
            length: 3.619846757804,
            breakpoints: &bp,
            offset: &off,
            integrator: &int,
        };
        let (nodes, fail) = spec.march();
        println!(
            "a = {a}: {} nodes, failure {:?}",
            nodes.len(),
            fail.map(|f| f.to_string())
        );
        for n in &nodes {
            println!("   {:?}", n);
        }
    }
}
