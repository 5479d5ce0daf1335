//! f64 against artlib 0.1.12's compiled `FuzzyART` (data bounds pinned to [0,1]): label for label and
//! weight for weight (bit-exact). The expected files were produced by `tests/data/gen_artlib.py`.

use fuzzy_art::{FuzzyArt, FuzzyArtParams};

/// (rho, alpha, beta, d), as in `gen_artlib.py`.
const CASES: [(f64, f64, f64, usize); 6] = [
    (0.9, 0.001, 1.0, 5),
    (0.75, 0.001, 1.0, 2),
    (0.5, 0.01, 0.5, 5),
    (0.95, 0.001, 0.1, 3),
    (0.9, 0.001, 1.0, 5),
    (0.625, 0.0001, 0.25, 4),
];

fn read(name: &str) -> String {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn csv(text: &str) -> Vec<Vec<f64>> {
    text.lines().map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect()
}

#[test]
fn f64_reproduces_artlib_labels_and_weights() {
    for (k, &(rho, alpha, beta, d)) in CASES.iter().enumerate() {
        let data = csv(&read(&format!("case_{k}.data.csv")));
        let labels: Vec<usize> =
            read(&format!("case_{k}.labels.txt")).lines().map(|l| l.parse().unwrap()).collect();
        let weights = csv(&read(&format!("case_{k}.weights.csv")));
        let p = FuzzyArtParams::<f64>::default().vigilance(rho).choice(alpha).learning_rate(beta);
        let mut art = FuzzyArt::new(p.check().unwrap(), d).unwrap();
        let got = art.fit(&data.concat(), 1).unwrap();
        assert_eq!(got.len(), labels.len());
        let first_diff = got.iter().zip(&labels).position(|(a, b)| a != b);
        assert_eq!(first_diff, None, "case {k}: first label difference");
        let protos = art.prototypes();
        assert_eq!(protos.len(), weights.len(), "case {k}: categories");
        for (j, (a, b)) in protos.iter().zip(&weights).enumerate() {
            let ab: Vec<u64> = a.iter().map(|v| v.to_bits()).collect();
            let bb: Vec<u64> = b.iter().map(|v| v.to_bits()).collect();
            assert_eq!(ab, bb, "case {k}: weights of category {j}");
        }
    }
}
