use flexkin_sim::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let c = HubConfig { segments: args[1].parse().unwrap(), dt: args[2].parse().unwrap(), duration: 0.5, ..Default::default() };
    let r = simulate(&Config::Hub(c)).unwrap();
    println!("wall/sim s = {}", r.metadata["wall_time_per_simulated_s"]);
}
