//! The paper's energy-model loss (Section III), as a reference in `f64`.
//!
//! For a batch of energies E_i with labels y_i (feasible or not) and temperature t:
//! - L_nll = mean over positives of E/t, plus log Z with Z = sum over the whole batch of
//!   exp(-E/t) (computed as a log-sum-exp);
//! - L_con = mean over positives of E/t minus mean over negatives of E/t;
//! - L_reg = mean over positives of (E/t)^2 plus mean over negatives of (E/t)^2;
//! - L = L_nll + L_con + alpha * L_reg.
//!
//! The paper writes the means as expectations over poses, then over the grasps feasible (or not)
//! at each pose; over a batch these are the batch means of the positives and of the negatives.
//! Batches must hold both classes.

/// The loss and its three parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loss {
    /// L_nll: the negative log-likelihood part.
    pub nll: f64,
    /// L_con: the contrastive part.
    pub con: f64,
    /// L_reg: the regularisation part, before `alpha`.
    pub reg: f64,
    /// L = L_nll + L_con + alpha * L_reg.
    pub total: f64,
}

/// The loss of a batch; `None` when the batch lacks positives or negatives.
pub fn ebm_loss(energies: &[f64], labels: &[bool], t: f64, alpha: f64) -> Option<Loss> {
    let (mut sp, mut sn, mut qp, mut qn, mut np, mut nn) = (0.0, 0.0, 0.0, 0.0, 0usize, 0usize);
    for (&e, &l) in energies.iter().zip(labels) {
        let x = e / t;
        if l {
            sp += x;
            qp += x * x;
            np += 1;
        } else {
            sn += x;
            qn += x * x;
            nn += 1;
        }
    }
    if np == 0 || nn == 0 {
        return None;
    }
    let m = energies
        .iter()
        .map(|e| -e / t)
        .fold(f64::NEG_INFINITY, f64::max);
    let log_z = m + energies
        .iter()
        .map(|e| (-e / t - m).exp())
        .sum::<f64>()
        .ln();
    let (mp, mn) = (sp / np as f64, sn / nn as f64);
    let nll = mp + log_z;
    let con = mp - mn;
    let reg = qp / np as f64 + qn / nn as f64;
    Some(Loss {
        nll,
        con,
        reg,
        total: nll + con + alpha * reg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_a_hand_computation() {
        // energies 1, 2 (feasible) and 3, 4 (infeasible), t = 0.5, alpha = 0.2
        let e = [1.0, 2.0, 3.0, 4.0];
        let l = [true, true, false, false];
        let x = |v: f64| v / 0.5;
        let mp = (x(1.0) + x(2.0)) / 2.0; // 3
        let mn = (x(3.0) + x(4.0)) / 2.0; // 7
        let z: f64 = e.iter().map(|&v| (-x(v)).exp()).sum();
        let nll = mp + z.ln();
        let con = mp - mn;
        let reg = (x(1.0).powi(2) + x(2.0).powi(2)) / 2.0 + (x(3.0).powi(2) + x(4.0).powi(2)) / 2.0;
        let got = ebm_loss(&e, &l, 0.5, 0.2).unwrap();
        assert!((got.nll - nll).abs() < 1e-12);
        assert!((got.con - (-4.0)).abs() < 1e-12 && (got.con - con).abs() < 1e-12);
        assert!((got.reg - 10.0 - 50.0).abs() < 1e-12 && (got.reg - reg).abs() < 1e-12);
        assert!((got.total - (nll + con + 0.2 * reg)).abs() < 1e-12);
    }

    #[test]
    fn log_z_is_stable_for_large_energies() {
        let l = ebm_loss(&[-800.0, 900.0], &[true, false], 0.5, 0.2).unwrap();
        assert!(l.total.is_finite());
    }

    #[test]
    fn one_class_batches_are_refused() {
        assert!(ebm_loss(&[1.0, 2.0], &[true, true], 0.5, 0.2).is_none());
    }
}
