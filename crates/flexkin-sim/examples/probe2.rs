use flexkin_sim::*;
fn main() {
    let c = CantileverConfig { segments: 4, dt: 1e-3, duration: 2.0, tip_load: 0.005, damping_ratio: 1.0, sample_rate: 10.0, ..Default::default() };
    let r = simulate(&Config::Cantilever(c.clone())).unwrap();
    let ei = c.link.ei(); let l = c.link.length;
    println!("ref {:e}", 0.005*l.powi(3)/(3.0*ei));
    for (t, w) in r.get("t").unwrap().iter().zip(r.get("tip_deflection").unwrap()) { println!("{t} {w:e}"); }
    println!("{}", serde_json::to_string_pretty(&r.metadata["derived"]).unwrap());
}
