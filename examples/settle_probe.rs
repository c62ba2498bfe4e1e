// Exploration: cargo run --profile release-test --example settle_probe -- CASE CELL_D VISC_TIMES STEPS
use fracseal::run::Backends;
use fracseal::validation::settling::{self, SettlingSettings};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let i: usize = a[1].parse().unwrap();
    let s = SettlingSettings {
        cell_size_d: a[2].parse().unwrap(),
        viscous_times: a[3].parse().unwrap(),
        steps: a[4].parse().unwrap(),
        undisturbed_velocity: a[5] == "on",
        start_on_face: a[6] == "face",
    };
    let c = settling::cases()[i];
    let r = settling::run(&c, &s, &Backends::native()).unwrap();
    let w = c.drag_law_velocity();
    println!(
        "{} {:?}: err {:+.3} % drift {:+.3} % eps {:.4} dt {:.2e} T {:.3e}",
        c.label(),
        a,
        100.0 * (r.velocity / w - 1.0),
        100.0 * r.drift,
        r.eps,
        r.cfd_step,
        r.duration
    );
}
