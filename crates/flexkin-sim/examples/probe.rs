use flexkin_sim::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args[1].parse().unwrap();
    let dt: f64 = args[2].parse().unwrap();
    let dur: f64 = args[3].parse().unwrap();
    let mut c = CantileverConfig { segments: n, dt, duration: dur, tip_load: 0.005, damping_ratio: 1.0, sample_rate: 1.0/dt/ (if dt<1e-3 {10.0} else {1.0}), ..Default::default() };
    let t = std::time::Instant::now();
    let r = simulate(&Config::Cantilever(c.clone())).unwrap();
    let ei = c.link.ei(); let l = c.link.length;
    let w = *r.get("tip_deflection").unwrap().last().unwrap();
    let th = *r.get("tip_slope").unwrap().last().unwrap();
    println!("static N={n} w={w:e} rel={:e} th rel={:e} wall={:?}", w/(0.005*l.powi(3)/(3.0*ei))-1.0, th/(0.005*l*l/(2.0*ei))-1.0, t.elapsed());
    c.tip_load = 0.0; c.initial_tip_load = 0.005; c.damping_ratio = 0.0;
    let t = std::time::Instant::now();
    let r = simulate(&Config::Cantilever(c.clone())).unwrap();
    let e = r.get("energy").unwrap();
    println!("pluck wall={:?} e0={:e} emax={:e} eend={:e} w0={:e}", t.elapsed(), e[0], e.iter().cloned().fold(0./0., f64::max), e.last().unwrap(), r.get("tip_deflection").unwrap()[0]);
}
