//! Shared-grasp pairs synthesised from per-pose labels: the poses of a split are drawn
//! independently (stratified, with `sampling: latin_hypercube`, but each still from the same
//! marginal), so any two of them are a random (initial, goal) pair whose shared labels are the
//! logical and of their feasibility masks, and whose joint energy is the sum of theirs. A
//! split of P poses holds P (P - 1) / 2 such pairs where planning pairs them gives P / 2: the
//! paper picks h_s on pairs synthesised this way, and with all of them the threshold, and the
//! figures scored on them, vary far less.

/// The most (pair, grasp) rows of the validation split's synthesised pairs that pick h_s: all
/// 139k pairs of Table II's 528 validation poses fit.
pub const THRESHOLD_ROWS: usize = 8_000_000;

/// Pose pairs among `poses` independent poses: all of them when their `n` grasps each make at
/// most `cap` rows, else pose i with poses i + 1, .., i + d (cyclically) for the largest d that
/// fits; distinct pairs either way.
pub fn pose_pairs(poses: usize, n: usize, cap: usize) -> Vec<(usize, usize)> {
    let all = poses * poses.saturating_sub(1) / 2;
    // past half the poses, offsets would give some pairs twice
    let half = poses.saturating_sub(1) / 2;
    if all * n <= cap || half == 0 {
        return (0..poses)
            .flat_map(|i| (i + 1..poses).map(move |k| (i, k)))
            .collect();
    }
    let d = (cap / (poses * n).max(1)).clamp(1, half);
    (0..poses)
        .flat_map(|i| (1..=d).map(move |o| (i, (i + o) % poses)))
        .collect()
}

/// J's joint energies E_a + E_b and the shared labels of the [`pose_pairs`] of per-pose energies
/// and labels, grasp by grasp, within at most `cap` rows. `blocks` are each source's rows,
/// pose-major: (first row, poses, grasps); pairs stay within a source.
pub fn joint_of_pairs(
    e: &[f32],
    y: &[bool],
    blocks: &[(usize, usize, usize)],
    cap: usize,
) -> (Vec<f32>, Vec<bool>) {
    let (mut joint, mut shared) = (Vec::new(), Vec::new());
    let cap = cap / blocks.len().max(1);
    for &(first, poses, n) in blocks {
        for (i, k) in pose_pairs(poses, n, cap) {
            let (a, b) = (first + i * n, first + k * n);
            joint.extend((0..n).map(|g| e[a + g] + e[b + g]));
            shared.extend((0..n).map(|g| y[a + g] && y[b + g]));
        }
    }
    (joint, shared)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_pairs_are_all_pairs_when_they_fit_and_distinct_when_not() {
        let all = pose_pairs(5, 3, 30);
        assert_eq!(all.len(), 10);
        assert!(all.iter().all(|&(i, k)| i < k && k < 5));
        // 10 pairs x 3 grasps = 30 rows fit; 29 do not: pose i with i + 1 (cyclically), 5 pairs
        let some = pose_pairs(5, 3, 29);
        assert_eq!(some, vec![(0, 1), (1, 2), (2, 3), (3, 4), (4, 0)]);
        // no pair twice, in either order, and none of a pose with itself
        let wide = pose_pairs(101, 1, 2020);
        assert_eq!(wide.len(), 101 * 20);
        let mut seen = std::collections::HashSet::new();
        for &(i, k) in &wide {
            assert_ne!(i, k);
            assert!(seen.insert((i.min(k), i.max(k))), "({i}, {k}) twice");
        }
        assert!(pose_pairs(1, 4, 100).is_empty());
        assert_eq!(pose_pairs(2, 4, 1), vec![(0, 1)], "one pair is never cut");
    }

    #[test]
    fn joint_energies_sum_the_same_grasp_at_both_poses_within_each_source() {
        // source 0: 3 poses x 2 grasps; source 1: 2 poses x 1 grasp
        let e = [0.0, 1.0, 10.0, 11.0, 20.0, 21.0, 100.0, 200.0];
        let y = [true, true, true, false, false, true, true, true];
        let blocks = [(0, 3, 2), (6, 2, 1)];
        let (joint, shared) = joint_of_pairs(&e, &y, &blocks, 1000);
        assert_eq!(
            joint,
            vec![10.0, 12.0, 20.0, 22.0, 30.0, 32.0, 300.0],
            "pairs (0, 1), (0, 2), (1, 2), then source 1's one pair"
        );
        assert_eq!(shared, vec![true, false, false, true, false, false, true]);
    }
}
