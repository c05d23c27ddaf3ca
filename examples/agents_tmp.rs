// Temporary driver for the agents work (deleted when done).
use skyhaul::agents::{train, Method};
use skyhaul::table::PhaseTable;
use skyhaul::Scenario;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mut s = Scenario::paper();
    if let Some(extra) = args.get(3) {
        let over: skyhaul::agents::AgentSettings = toml::from_str(extra).unwrap();
        s.agents = over;
    }
    let dir = Path::new("/tmp/skyhaul-tables");
    let tables: Vec<PhaseTable> =
        (0..s.phases.count).map(|p| PhaseTable::read(dir, p, Some(&s.model_hash())).unwrap()).collect();
    let methods = Method::parse_list(args.get(1).map(String::as_str).unwrap_or("all")).unwrap();
    let seeds: usize = args.get(2).map(|x| x.parse().unwrap()).unwrap_or(10);
    let r = train(&s, &tables, &methods, seeds, Path::new("/tmp/agents-work/out")).unwrap();
    println!("wall {:.2} s", r.wall_seconds);
    for m in &r.methods {
        println!("{} ({:.2} s cpu)", m.method, m.seconds);
        for p in &m.phases {
            println!(
                "  phase {} opt {:.4} final {:.4} [{:.4},{:.4}] ratio {:.3} avg {:.4} it95 {:.0} never {}",
                p.phase, p.opt_reward, p.final_mean, p.final_lo, p.final_hi, p.final_ratio, p.average_mean,
                p.iterations_to_95_mean, p.never_reached_95
            );
        }
    }
}
