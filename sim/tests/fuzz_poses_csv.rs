//! A bounded run of the `poses_csv` fuzz target's check (the same code,
//! `fuzz/checks/poses_csv.rs`) over pose files like users write and 30,000
//! seeded mutations of them: any text gives poses or an error, never a
//! panic, and what the reader accepts is finite.

#[path = "../../fuzz/checks/poses_csv.rs"]
mod checks;
#[path = "../../fuzz/checks/mutate.rs"]
mod mutate;

#[test]
fn damaged_pose_files_give_poses_or_an_error_never_a_panic() {
    let seeds: Vec<Vec<u8>> = [
        "0.1,0.2\n-0.5,0.3,1.57\n0.9,-0.4\n",
        "# x,y,theta\n0,0,0\n0.5,0.5,3.14\n\n-1.0,0.8,-1.2\n",
        "1e-3,2e-1\n-0.0,+0.4,6.28\r\n0.3 , 0.7\n",
        "x,y\n0,0\n",
        "0.1,0.2,0.3,0.4\nnan,0\ninf,-inf\n1e309,0\n",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect();
    for input in mutate::mutations(&seeds, 30_000, 2) {
        checks::check(&input);
    }
}
