//! `FuzzyArtCore`: a `fuzzy_art::FuzzyArt` in `f32` or `f64` over numpy arrays.

use std::borrow::Cow;
use std::fmt::Display;
use std::num::NonZeroUsize;
use std::str::FromStr;

use fuzzy_art::{FuzzyArt, FuzzyArtError, FuzzyArtParams, FuzzyArtValidParams, ParamsError};
use numpy::{Element, IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// The two precisions, one network each.
#[derive(Clone, Debug)]
enum Net {
    F32(FuzzyArt<f32>),
    F64(FuzzyArt<f64>),
}

/// A float the binding handles: a model precision that numpy knows and that parses from text.
trait Scalar: fuzzy_art::Float + Element + Display {
    /// numpy's name of the type.
    const DTYPE: &'static str;
    /// A Python float read as a config file would be: through its shortest decimal text (so
    /// `rho=0.9` in `float32` is the `f32` nearest 0.9, not the `f64` nearest 0.9 rounded again).
    fn from_python(v: f64) -> Self;
    /// Widens exactly to f64.
    fn widen(self) -> f64;
}

impl Scalar for f32 {
    const DTYPE: &'static str = "float32";
    fn from_python(v: f64) -> Self {
        // `{:?}` of an f64 is its shortest round-trip decimal (or NaN / inf), which always parses.
        f32::from_str(&format!("{v:?}")).unwrap_or(v as f32)
    }
    fn widen(self) -> f64 {
        f64::from(self)
    }
}

impl Scalar for f64 {
    const DTYPE: &'static str = "float64";
    fn from_python(v: f64) -> Self {
        v
    }
    fn widen(self) -> f64 {
        self
    }
}

fn from_python<F: Scalar>(v: f64) -> F {
    F::from_python(v)
}

/// Checked parameters of precision `F`; errors name the Python parameter and the value.
fn params<F: Scalar>(
    rho: f64,
    alpha: f64,
    beta: f64,
    max_categories: Option<i64>,
) -> PyResult<FuzzyArtValidParams<F>> {
    let max = match max_categories {
        None => None,
        Some(m) => Some(usize::try_from(m).ok().and_then(NonZeroUsize::new).ok_or_else(|| {
            PyValueError::new_err(format!("max_categories must be None or an integer >= 1, got {m}"))
        })?),
    };
    FuzzyArtParams::<F>::default()
        .vigilance(from_python(rho))
        .choice(from_python(alpha))
        .learning_rate(from_python(beta))
        .max_categories(max)
        .check()
        .map_err(|e| PyValueError::new_err(params_message::<F>(&e, rho, alpha, beta)))
}

/// `v` as given, plus what it became in precision `F` when that is what broke it (a finite value
/// that overflows to inf or underflows to 0 in float32).
fn shown<F: Scalar>(v: f64) -> String {
    let c = F::from_python(v).widen();
    if v.is_finite() && v != 0.0 && (c.is_infinite() || c == 0.0) {
        format!("{v:?} ({c:?} in {})", F::DTYPE)
    } else {
        format!("{v:?}")
    }
}

fn params_message<F: Scalar>(e: &ParamsError, rho: f64, alpha: f64, beta: f64) -> String {
    match e {
        ParamsError::Vigilance { .. } => {
            format!("rho (vigilance) must be in [0, 1], got {}", shown::<F>(rho))
        }
        ParamsError::Choice { .. } => {
            format!("alpha (choice) must be finite and > 0, got {}", shown::<F>(alpha))
        }
        ParamsError::LearningRate { .. } => {
            format!("beta (learning rate) must be in (0, 1], got {}", shown::<F>(beta))
        }
        ParamsError::NotANumber { field } => {
            let name = match *field {
                "vigilance" => "rho",
                "choice" => "alpha",
                _ => "beta",
            };
            format!("{name} ({field}) must be a number, got NaN")
        }
        other => other.to_string(),
    }
}

/// The rows of a 2-D array as one row-major slice: borrowed when the array is C-contiguous (no
/// copy), copied in row order otherwise. Checks the number of columns.
fn rows<'a, F: Scalar>(x: &'a PyReadonlyArray2<'_, F>, input_dim: Option<usize>) -> PyResult<Cow<'a, [F]>> {
    let [_, cols] = x.shape() else { unreachable!("a 2-D array has two dimensions") };
    if let Some(d) = input_dim
        && *cols != d
    {
        return Err(PyValueError::new_err(format!(
            "X has {cols} features, but FuzzyART is expecting {d} features as input (wrong number of columns)"
        )));
    }
    if *cols == 0 {
        return Err(PyValueError::new_err("X has 0 features (columns); FuzzyART needs at least 1"));
    }
    Ok(match x.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(x.as_array().iter().copied().collect()),
    })
}

/// A `FuzzyArtError` of a data set as a Python exception naming the row, column and value.
fn data_error<F: Scalar>(e: FuzzyArtError) -> PyErr {
    match e {
        FuzzyArtError::RowOutOfRange { row, index, value } => {
            // The value was widened exactly to f64; show it in the model's precision.
            let shown = from_python::<F>(value);
            // scikit-learn's wording for negative input, which its estimator checks look for.
            let negative = if value < 0.0 { "Negative values in data: " } else { "" };
            PyValueError::new_err(format!(
                "{negative}X[{row}, {index}] = {shown}: row {row}, column {index} is not a finite value in \
                 [0, 1] (FuzzyART takes X already scaled to [0, 1]; nothing is rescaled)"
            ))
        }
        FuzzyArtError::Empty => PyValueError::new_err("FuzzyART has no categories yet: fit it first"),
        other => PyValueError::new_err(other.to_string()),
    }
}

fn labels_array(py: Python<'_>, labels: Vec<usize>) -> Bound<'_, PyArray1<i64>> {
    // Category counts are far below i64::MAX.
    labels.into_iter().map(|l| l as i64).collect::<Vec<_>>().into_pyarray(py)
}

fn extract<'py, F: Scalar>(x: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray2<'py, F>> {
    x.extract::<PyReadonlyArray2<'py, F>>().map_err(|_| {
        PyTypeError::new_err(format!("X must be a 2-D numpy array of dtype {} (the model's dtype)", F::DTYPE))
    })
}

fn fit_net<F: Scalar>(
    py: Python<'_>,
    art: &mut FuzzyArt<F>,
    x: &Bound<'_, PyAny>,
    epochs: usize,
) -> PyResult<Vec<usize>> {
    let x = extract::<F>(x)?;
    let data = rows(&x, Some(art.input_dim()))?;
    py.detach(|| art.fit(&data, epochs)).map_err(data_error::<F>)
}

fn predict_net<F: Scalar>(py: Python<'_>, art: &FuzzyArt<F>, x: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    let x = extract::<F>(x)?;
    let data = rows(&x, Some(art.input_dim()))?;
    py.detach(|| art.labels(&data)).map_err(data_error::<F>)
}

fn weights_net<'py, F: Scalar>(py: Python<'py>, art: &FuzzyArt<F>) -> PyResult<Bound<'py, PyAny>> {
    let (n, two_d) = (art.n_categories(), art.state_dim());
    let flat: Vec<F> = art.prototypes().concat();
    Ok(PyArray1::from_vec(py, flat).reshape([n, two_d])?.into_any())
}

/// Fuzzy ART (Carpenter, Grossberg & Rosen 1991) of `fuzzy_art`, in `float32` or `float64`, over
/// 2-D numpy arrays of rows in [0, 1]. `artpilot.FuzzyART` is the scikit-learn face of it.
#[pyclass(module = "artpilot._native", name = "FuzzyArtCore")]
#[derive(Clone, Debug)]
pub(crate) struct FuzzyArtCore {
    net: Net,
}

#[pymethods]
impl FuzzyArtCore {
    /// An empty network for rows of `input_dim` columns.
    #[new]
    #[pyo3(signature = (input_dim, rho = 0.9, alpha = 0.001, beta = 1.0, max_categories = None, dtype = "float64"))]
    fn new(
        input_dim: usize,
        rho: f64,
        alpha: f64,
        beta: f64,
        max_categories: Option<i64>,
        dtype: &str,
    ) -> PyResult<Self> {
        let dim_error = |e: FuzzyArtError| PyValueError::new_err(format!("input_dim: {e}"));
        let net = match dtype {
            "float64" => Net::F64(
                FuzzyArt::new(params(rho, alpha, beta, max_categories)?, input_dim).map_err(dim_error)?,
            ),
            "float32" => Net::F32(
                FuzzyArt::new(params(rho, alpha, beta, max_categories)?, input_dim).map_err(dim_error)?,
            ),
            other => {
                return Err(PyValueError::new_err(format!(
                    "dtype must be \"float64\" or \"float32\", got {other:?}"
                )));
            }
        };
        Ok(Self { net })
    }

    /// Learns from every row of `x` (2-D, the model's dtype), `epochs` passes in row order, and
    /// returns each row's category (int64) as presented in the last pass. Every row is checked
    /// before anything is learnt.
    #[pyo3(signature = (x, epochs = 1))]
    fn partial_fit<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        epochs: usize,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        if epochs == 0 {
            return Err(PyValueError::new_err("epochs must be an integer >= 1, got 0"));
        }
        let labels = match &mut self.net {
            Net::F32(a) => fit_net(py, a, x, epochs)?,
            Net::F64(a) => fit_net(py, a, x, epochs)?,
        };
        Ok(labels_array(py, labels))
    }

    /// The category of every row of `x` without learning: the first category passing vigilance in
    /// choice order, else the best-choice category.
    fn predict<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let labels = match &self.net {
            Net::F32(a) => predict_net(py, a, x)?,
            Net::F64(a) => predict_net(py, a, x)?,
        };
        Ok(labels_array(py, labels))
    }

    /// The prototypes, complement-coded, shape [n_categories, 2 * input_dim], in order of creation.
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.net {
            Net::F32(a) => weights_net(py, a),
            Net::F64(a) => weights_net(py, a),
        }
    }

    /// Number of committed categories.
    #[getter]
    fn n_categories(&self) -> usize {
        match &self.net {
            Net::F32(a) => a.n_categories(),
            Net::F64(a) => a.n_categories(),
        }
    }

    /// Number of input columns d.
    #[getter]
    fn input_dim(&self) -> usize {
        match &self.net {
            Net::F32(a) => a.input_dim(),
            Net::F64(a) => a.input_dim(),
        }
    }

    /// The model's precision, `"float32"` or `"float64"`.
    #[getter]
    fn dtype(&self) -> &'static str {
        match &self.net {
            Net::F32(_) => f32::DTYPE,
            Net::F64(_) => f64::DTYPE,
        }
    }

    /// How many reported match values were clamped from 1 + rounding to 1 (see fuzzy-art's README).
    #[getter]
    fn match_clamped(&self) -> u64 {
        match &self.net {
            Net::F32(a) => a.match_clamped(),
            Net::F64(a) => a.match_clamped(),
        }
    }

    /// The model in fuzzy-art's serde format (JSON, shortest round-trip floats: exact).
    fn to_json(&self) -> PyResult<String> {
        let text = match &self.net {
            Net::F32(a) => serde_json::to_string(a),
            Net::F64(a) => serde_json::to_string(a),
        };
        text.map_err(|e| PyValueError::new_err(format!("cannot serialise the FuzzyART model: {e}")))
    }

    /// A model from [`FuzzyArtCore::to_json`]'s text, in precision `dtype`; every part is checked.
    #[staticmethod]
    #[pyo3(signature = (text, dtype = "float64"))]
    fn from_json(text: &str, dtype: &str) -> PyResult<Self> {
        let bad = |e: serde_json::Error| PyValueError::new_err(format!("invalid saved FuzzyART model: {e}"));
        let net = match dtype {
            "float64" => Net::F64(serde_json::from_str(text).map_err(bad)?),
            "float32" => Net::F32(serde_json::from_str(text).map_err(bad)?),
            other => {
                return Err(PyValueError::new_err(format!(
                    "dtype must be \"float64\" or \"float32\", got {other:?}"
                )));
            }
        };
        Ok(Self { net })
    }

    /// Pickle support: rebuilt by `from_json` from the serde format.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, &'static str))> {
        let this = slf.borrow();
        let ctor = slf.get_type().getattr("from_json")?;
        Ok((ctor, (this.to_json()?, this.dtype())))
    }

    fn __repr__(&self) -> String {
        format!(
            "FuzzyArtCore(dtype={:?}, input_dim={}, n_categories={})",
            self.dtype(),
            self.input_dim(),
            self.n_categories()
        )
    }
}
