//! The animation's frames (`deployment.gif`): every k-th output row from the first
//! and the last row, at most `MAX_ANIMATION_FRAMES` of them.

use netcast_core::Scenario;
use netcast_io::record::{animation_stride, MAX_ANIMATION_FRAMES};

#[test]
fn the_stride_keeps_at_most_the_frame_limit_with_the_last_row() {
    for rows in 1..5000 {
        let k = animation_stride(rows);
        let on_stride = (rows - 1) / k + 1;
        let frames = on_stride + usize::from(!(rows - 1).is_multiple_of(k));
        assert!(frames <= MAX_ANIMATION_FRAMES, "{rows} rows: {frames} frames");
        if k > 1 {
            // The smallest k: one less would pass the limit.
            let j = k - 1;
            let more = (rows - 1) / j + 1 + usize::from(!(rows - 1).is_multiple_of(j));
            assert!(more > MAX_ANIMATION_FRAMES, "{rows} rows: k = {j} would fit ({more} frames)");
        }
    }
    assert_eq!(animation_stride(MAX_ANIMATION_FRAMES), 1, "as many rows as frames: every row");
}

/// A 2.05 s flight has 206 rows: k = 3 keeps rows 0, 3, ..., 204, and the last
/// frame is row 205 at the flight's end (it was row 204, 2.04 s).
#[test]
fn the_last_frame_is_the_flight_s_end() {
    let mut s = Scenario::default();
    s.set("duration", "2.05").unwrap();
    s.set("net.nodes_per_edge", "4").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let case = netcast_io::run_case("short", &s, tmp.path(), false, &|_| {}).unwrap();
    let rows = &case.series.rows;
    assert_eq!(rows.len(), 206);
    let frames: Vec<usize> = case.animation.iter().map(|f| f.index).collect();
    let mut expected: Vec<usize> = (0..206).step_by(3).collect();
    expected.push(205);
    assert_eq!(frames, expected);
    let last = case.animation.last().unwrap();
    assert_eq!(last.t_s, rows.last().unwrap().t_s);
    assert!((last.t_s - 2.05).abs() < 1e-9, "{}", last.t_s);
}
