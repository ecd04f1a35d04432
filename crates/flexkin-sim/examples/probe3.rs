use flexkin_sim::*;
use flexkin_sim::geometry::DeltaKinematics;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut c = DeltaConfig::default();
    c.duration = args[1].parse().unwrap();
    c.segments = args[2].parse().unwrap();
    c.dt = args[3].parse().unwrap();
    if args.len() > 4 && args[4] != "-" { c.substeps = args[4].parse().unwrap(); }
    if args.len() > 5 && args[5] != "-" { c.geometry.joint_cross_inertia = args[5].parse().unwrap(); }
    if args.len() > 6 { c.gravity = false; }
    let r = simulate(&Config::Delta(c.clone())).unwrap();
    let kin = DeltaKinematics::new(&c.geometry, c.link.length);
    let t = r.get("t").unwrap();
    let mut maxdiff: f64 = 0.0; let mut maxflex: f64 = 0.0;
    for k in 0..r.len() {
        let q = [r.get("l1_motor_angle").unwrap()[k], r.get("l2_motor_angle").unwrap()[k], r.get("l3_motor_angle").unwrap()[k]];
        let p = kin.forward(q).unwrap();
        let d: Vec<f64> = (1..=3).map(|i| r.get(&format!("l{i}_tip_deflection")).unwrap()[k]).collect();
        let l = c.link.length;
        let pf = kin.forward_with_lengths(q, [ (l*l+d[0]*d[0]).sqrt(), (l*l+d[1]*d[1]).sqrt(), (l*l+d[2]*d[2]).sqrt()]).unwrap();
        let ps = [r.get("tcp_x").unwrap()[k], r.get("tcp_y").unwrap()[k], r.get("tcp_z").unwrap()[k]];
        let e = ((ps[0]-p.x).powi(2)+(ps[1]-p.y).powi(2)+(ps[2]-p.z).powi(2)).sqrt();
        let ef = ((ps[0]-pf.x).powi(2)+(ps[1]-pf.y).powi(2)+(ps[2]-pf.z).powi(2)).sqrt();
        maxdiff = maxdiff.max(e); maxflex = maxflex.max(ef);
        if k % (r.len()/10).max(1) == 0 { println!("t={:.3} tcp={:?} rigid={:?} d={:?} rot={:e} loop={:e} E={:e}", t[k], ps, p, d, r.get("platform_rot_angle").unwrap()[k], r.get("loop_error_max").unwrap()[k], r.get("energy").unwrap()[k]); }
    }
    println!("max |tcp - rigid| = {maxdiff:e}, max |tcp - flexDK| = {maxflex:e}");
    println!("{}", serde_json::to_string_pretty(&r.metadata["derived"]).unwrap());
    println!("wall/sim s = {}", r.metadata["wall_time_per_simulated_s"]);
}
