//! The paper's generalization tables (Ye & Zhou, Tables 3 and 4), as printed there.

use crate::spec::{ArmKind, PaperTable};

/// The paper's Table 3 (2D generalization): per index DDPG, FARTDDPG, curiosity-FARTDDPG; then Avg.
pub const PAPER_TABLE3: [[f64; 3]; 10] = [
    [402.1587914, 463.9824723, 485.2187719],
    [428.2318722, 477.4526018, 502.6054528],
    [443.5647921, 436.1044782, 521.7320514],
    [392.1581487, 444.8412965, 495.5421385],
    [405.4825972, 432.4214802, 528.4587021],
    [410.5682391, 439.0021472, 540.2870250],
    [450.5819462, 457.6185439, 503.9726114],
    [420.2124387, 474.2588754, 522.1586210],
    [387.8738531, 450.5487125, 509.1872348],
    [399.0856812, 461.2487101, 483.1678992],
];
/// The Avg row of the paper's Table 3.
pub const PAPER_TABLE3_AVG: [f64; 3] = [413.9918360, 453.7479318, 509.2330508];
/// The paper's Table 4 (TORCS generalization).
pub const PAPER_TABLE4: [[f64; 3]; 10] = [
    [1423.4877512, 1608.2657487, 1615.0354857],
    [1355.1812371, 1675.0455745, 1586.1158741],
    [1379.3079422, 1712.4673205, 1660.7321582],
    [1540.8125469, 1592.2451154, 1625.5108713],
    [1457.2272813, 1648.6064821, 1691.2198741],
    [1360.2079857, 1642.2379872, 1614.0560822],
    [1430.7457861, 1703.0189726, 1652.6510528],
    [1320.9582124, 1622.1678135, 1645.6008758],
    [1367.8956473, 1549.1878915, 1669.3562472],
    [1405.0785421, 1683.4854633, 1621.9223014],
];
/// The Avg row of the paper's Table 4.
pub const PAPER_TABLE4_AVG: [f64; 3] = [1404.0902932, 1643.6728369, 1638.2200823];

impl PaperTable {
    /// The table's rows: per "Index", [DDPG, FARTDDPG, curiosity-FARTDDPG].
    pub fn rows(self) -> &'static [[f64; 3]; 10] {
        match self {
            Self::Table3 => &PAPER_TABLE3,
            Self::Table4 => &PAPER_TABLE4,
        }
    }

    /// The table's printed Avg row.
    pub fn avg(self) -> [f64; 3] {
        match self {
            Self::Table3 => PAPER_TABLE3_AVG,
            Self::Table4 => PAPER_TABLE4_AVG,
        }
    }

    /// `Table 3` or `Table 4`.
    pub fn label(self) -> &'static str {
        match self {
            Self::Table3 => "Table 3",
            Self::Table4 => "Table 4",
        }
    }
}

/// The paper's column of an arm kind (0 DDPG, 1 FARTDDPG, 2 curiosity-FARTDDPG).
pub fn paper_column(kind: ArmKind) -> usize {
    match kind {
        ArmKind::Plain => 0,
        ArmKind::Clustered => 1,
        ArmKind::Curious => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn printed_avg_rows_are_the_column_means() {
        // The paper prints an Avg row; it must be the mean of its ten rows (to the printed digits).
        for t in [PaperTable::Table3, PaperTable::Table4] {
            for c in 0..3 {
                let m = t.rows().iter().map(|r| r[c]).sum::<f64>() / 10.0;
                assert!((m - t.avg()[c]).abs() < 1e-6, "{t:?} column {c}: {m} vs {}", t.avg()[c]);
            }
        }
    }
}
