//! The one signature rule of the task and constraint constructors, and its binder.
//!
//! Every task and constraint is built as `Class(model, required…, optional…, variable=None,
//! …, name=None)`: the model first (none for the model-free generic classes), then what the
//! class cannot do without, then options with defaults; `name` is always optional, last, and
//! defaults to the class name (`"<Class>_<frame>"` for classes bound to one frame). OpenSoT's
//! positional order, the name first (`Cartesian("ee", model, "hand", "world", x)`), is
//! accepted too whenever the first positional argument is a `str`; the force constraints also
//! accept OpenSoT's `(name, variable, model, …)`.
//!
//! The constructors take `(*args, **kwargs)` and declare their parameters once, in the
//! `text_signature` of their `#[new]` (what `inspect.signature` and the stubs show); the binder
//! reads that text back from the class, so that the parameter list exists in one place, and
//! names the parameter and both accepted orders when an argument has the wrong type.
//!
//! [`py_methods!`] writes that constructor and the methods that only delegate to the kernel: a
//! class's binding entry is `py_methods! { impl PyClass; new(args: "(model, …, name=None)") {
//! body } kernel Kernel in PyTask { fn get_error() => error; … } methods… }`.

/// The `#[pymethods]` block of a task or constraint class: its constructor, taking
/// `(*args, **kwargs)` bound by [`bind`] to the parameters of the text signature (`args`
/// names the bound arguments in `body`, which returns the class's initializer), with
/// OpenSoT's order given by `opensot` when it is not `name` followed by the others; then,
/// optionally, the methods that delegate to the kernel (`kernel Kernel in PyTask { … }` or
/// `in PyConstraint`): each `fn name(arg: Type, …) => method;` (attributes and doc comments
/// before it, e.g. `#[getter]`) calls `method(arg, …)` on the object's kernel of type `Kernel`
/// and returns its value to Python ([`crate::delegate::IntoPython`]; `None` for a setter, the
/// exception of a [`wbc::WbcError`]); then the class's other methods, as in any `#[pymethods]`
/// block.
macro_rules! py_methods {
    (
        impl $class:ident;

        new($args:ident: $signature:tt $(, opensot: $opensot:tt)?) $body:block

        kernel $kernel:ident in $holder:ident {
            $(
                $(#[$attr:meta])*
                fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $method:ident;
            )*
        }
        $($methods:tt)*
    ) => {
        py_methods! {
            impl $class;

            new($args: $signature $(, opensot: $opensot)?) $body

            $(
                $(#[$attr])*
                fn $name<'py>(
                    slf: &::pyo3::Bound<'py, Self>,
                    $($arg: $ty),*
                ) -> ::pyo3::PyResult<::pyo3::Bound<'py, ::pyo3::PyAny>> {
                    $crate::delegate::call::<$holder, $kernel>(slf.as_any(), |k| {
                        $crate::delegate::IntoPython::into_python(k.$method($($arg),*), slf.py())
                    })
                }
            )*
            $($methods)*
        }
    };
    (
        impl $class:ident;

        new($args:ident: $signature:tt $(, opensot: $opensot:tt)?) $body:block
        $($methods:tt)*
    ) => {
        #[::pyo3::pymethods]
        impl $class {
            #[new]
            #[pyo3(signature = (*args, **kwargs), text_signature = $signature)]
            fn new(
                args: &::pyo3::Bound<'_, ::pyo3::types::PyTuple>,
                kwargs: ::std::option::Option<&::pyo3::Bound<'_, ::pyo3::types::PyDict>>,
            ) -> ::pyo3::PyResult<::pyo3::PyClassInitializer<Self>> {
                let opensot: ::std::option::Option<&str> = py_methods!(@opensot $($opensot)?);
                let $args = $crate::signature::bind::<Self>(args, kwargs, opensot)?;
                $body
            }

            $($methods)*
        }
    };
    (@opensot) => { None };
    (@opensot $opensot:tt) => { Some($opensot) };
}

use pyo3::conversion::FromPyObjectOwned;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple, PyType};
use pyo3::PyTypeInfo;

use crate::model::PyModel;

/// One parameter of a text signature.
struct Param {
    name: String,
    /// Whether it has a default (else it is required).
    optional: bool,
    /// Whether it comes after `*` (keyword only).
    keyword_only: bool,
}

/// The parameters of a `(a, b=1, *, c=None)` text, `self` and `/` left out.
fn parse(text: &str) -> Vec<Param> {
    let inner = text.trim().trim_start_matches('(').trim_end_matches(')');
    let mut parts = Vec::new();
    let (mut depth, mut quote, mut start) = (0i32, None::<char>, 0usize);
    for (i, ch) in inner.char_indices() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '\'' | '"') => quote = Some(ch),
            (None, '(' | '[' | '{') => depth += 1,
            (None, ')' | ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    let mut keyword_only = false;
    let mut params = Vec::new();
    for part in parts.iter().map(|p| p.trim()).filter(|p| !p.is_empty()) {
        match part {
            "*" => keyword_only = true,
            "/" | "$self" | "self" | "$cls" => {}
            _ => {
                let name = part.split('=').next().unwrap_or(part).trim().to_string();
                params.push(Param {
                    name,
                    optional: part.contains('='),
                    keyword_only,
                });
            }
        }
    }
    params
}

/// The arguments of one constructor call, bound to the parameter names of its class.
pub(crate) struct Args<'py> {
    class: String,
    text: String,
    opensot: Option<String>,
    params: Vec<Param>,
    values: Vec<Option<Bound<'py, PyAny>>>,
}

/// Bind `args` / `kwargs` to the parameters of the class `T` (its `text_signature`). When the
/// first positional argument is a `str` and the class takes a `name`, the positional
/// arguments follow OpenSoT's order: `opensot` (a text like `"(name, variable, model, mu)"`)
/// or, by default, `name` then the other parameters in their order.
pub(crate) fn bind<'py, T: PyTypeInfo>(
    args: &Bound<'py, PyTuple>,
    kwargs: Option<&Bound<'py, PyDict>>,
    opensot: Option<&str>,
) -> PyResult<Args<'py>> {
    let py = args.py();
    let cls: Bound<'py, PyType> = py.get_type::<T>();
    let class: String = cls.name()?.extract()?;
    let text: String = cls.getattr("__text_signature__")?.extract()?;
    let params = parse(&text);
    let index = |name: &str| params.iter().position(|p| p.name == name);
    let mut values: Vec<Option<Bound<'py, PyAny>>> = vec![None; params.len()];
    let name_first =
        args.len() > 0 && args.get_item(0)?.is_instance_of::<PyString>() && index("name").is_some();
    let order: Vec<String> = if name_first {
        match opensot {
            Some(o) => parse(o).into_iter().map(|p| p.name).collect(),
            None => std::iter::once("name".to_string())
                .chain(
                    params
                        .iter()
                        .filter(|p| p.name != "name" && !p.keyword_only)
                        .map(|p| p.name.clone()),
                )
                .collect(),
        }
    } else {
        params
            .iter()
            .filter(|p| !p.keyword_only)
            .map(|p| p.name.clone())
            .collect()
    };
    let mut bound = Args {
        class,
        text,
        opensot: name_first
            .then(|| opensot.map_or_else(|| format!("({})", order.join(", ")), str::to_string)),
        params: Vec::new(),
        values: Vec::new(),
    };
    if args.len() > order.len() {
        return Err(bound.type_error(format!(
            "takes at most {} positional arguments, got {}",
            order.len(),
            args.len()
        )));
    }
    for (value, name) in args.iter().zip(&order) {
        let i =
            index(name).ok_or_else(|| bound.type_error(format!("has no parameter '{name}'")))?;
        values[i] = Some(value);
    }
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            let i = index(&key).ok_or_else(|| {
                bound.type_error(format!("got an unexpected keyword argument '{key}'"))
            })?;
            if values[i].is_some() {
                return Err(bound.type_error(format!("got multiple values for argument '{key}'")));
            }
            values[i] = Some(value);
        }
    }
    if let Some(p) = params
        .iter()
        .zip(&values)
        .find(|(p, v)| !p.optional && v.is_none())
    {
        return Err(bound.type_error(format!("missing the required argument '{}'", p.0.name)));
    }
    bound.params = params;
    bound.values = values;
    Ok(bound)
}

impl<'py> Args<'py> {
    /// A `TypeError` about this call, with the accepted orders.
    fn type_error(&self, what: String) -> PyErr {
        let opensot = match &self.opensot {
            Some(o) => format!("; read in OpenSoT's order {}{o}", self.class),
            None => String::new(),
        };
        PyTypeError::new_err(format!(
            "{}(): {what} (signature: {}{}{opensot})",
            self.class, self.class, self.text
        ))
    }

    fn slot(&self, name: &str) -> Option<&Bound<'py, PyAny>> {
        self.params
            .iter()
            .position(|p| p.name == name)
            .and_then(|i| self.values[i].as_ref())
    }

    /// The raw argument `name`, `None` when absent or `None`.
    pub(crate) fn any(&self, name: &str) -> Option<&Bound<'py, PyAny>> {
        self.slot(name).filter(|v| !v.is_none())
    }

    /// The argument `name` converted to `T`, `None` when absent or `None`; a wrong type is a
    /// `TypeError` naming the parameter.
    pub(crate) fn opt<T: FromPyObjectOwned<'py>>(&self, name: &str) -> PyResult<Option<T>> {
        self.any(name)
            .map(|v| {
                v.extract::<T>().map_err(|e| {
                    let e: PyErr = e.into();
                    let got = v
                        .get_type()
                        .fully_qualified_name()
                        .map(|n| n.to_string())
                        .unwrap_or_else(|_| "?".into());
                    self.type_error(format!(
                        "argument '{name}' cannot be a {got} ({})",
                        e.value(v.py())
                    ))
                })
            })
            .transpose()
    }

    /// The required (or defaulted by the caller) argument `name` as `T`.
    pub(crate) fn get<T: FromPyObjectOwned<'py>>(&self, name: &str) -> PyResult<T> {
        self.opt(name)?
            .ok_or_else(|| self.type_error(format!("argument '{name}' cannot be None")))
    }

    /// `name` as `T`, or `default` when absent.
    pub(crate) fn or<T: FromPyObjectOwned<'py>>(&self, name: &str, default: T) -> PyResult<T> {
        Ok(self.opt(name)?.unwrap_or(default))
    }

    /// The `model` argument.
    pub(crate) fn model(&self) -> PyResult<Bound<'py, PyModel>> {
        let m = self
            .any("model")
            .ok_or_else(|| self.type_error("argument 'model' cannot be None".into()))?;
        m.cast::<PyModel>().cloned().map_err(|_| {
            let got = m
                .get_type()
                .fully_qualified_name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into());
            self.type_error(format!("argument 'model' must be a wbc.Model, got a {got}"))
        })
    }

    /// The `name` argument, or `default` (the class name unless the class says otherwise).
    pub(crate) fn name_or(&self, default: impl FnOnce() -> String) -> PyResult<String> {
        Ok(self.opt::<String>("name")?.unwrap_or_else(default))
    }

    /// The `name` argument, or the class name.
    pub(crate) fn name(&self) -> PyResult<String> {
        self.name_or(|| self.class.clone())
    }
}
