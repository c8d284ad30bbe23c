use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::arena::{Arena, RobotParams};
use sim::initial::random_poses;
use sim::physics::World;
fn main() {
    let arena = Arena::default(); let n = 100;
    let poses = random_poses(n, &arena, 0.2, 42).unwrap();
    let mut world = World::new(arena, RobotParams::default(), &poses).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut goals: Vec<(f64, f64)> = (0..n).map(|_| (rng.random_range(-1.5..1.5), rng.random_range(-0.9..0.9))).collect();
    let mut last = 0;
    for k in 0..400 {
        for (i, goal) in goals.iter_mut().enumerate() {
            let r = world.robots()[i];
            let (dx, dy) = (goal.0 - r.x, goal.1 - r.y);
            if dx.hypot(dy) < 0.05 { *goal = (rng.random_range(-1.5..1.5), rng.random_range(-0.9..0.9)); }
            let e = dy.atan2(dx) - r.theta;
            world.set_command(i, 0.2 * e.cos().max(0.0), 4.0 * e.sin());
        }
        world.step();
        let b = world.counters().blocked_moves;
        if b != last {
            println!("step {k}: blocked +{} touching {:?}", b - last, world.touching_pairs());
            for &(i, j) in world.touching_pairs() {
                let (a, c) = (world.robots()[i as usize], world.robots()[j as usize]);
                println!("   {i}-{j} d={:.6} a=({:.4},{:.4}) c=({:.4},{:.4})", (a.x-c.x).hypot(a.y-c.y), a.x, a.y, c.x, c.y);
            }
            last = b;
            if k > 100 { break; }
        }
    }
}
