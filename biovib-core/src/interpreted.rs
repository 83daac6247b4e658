//! Models read at run time: a `#[lagrangian]` module in a `.rs` file, parsed, derived and
//! lowered by the same engine the macro uses, and evaluated through its tapes — every analysis
//! of a compiled model, without compiling.
//!
//! The tapes are the ones the macro writes out as Rust ([`Lowered`]), in the same layouts, so
//! the interpreted model computes what the compiled one does, operation for operation.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Dyn};

use crate::analysis::copy_out;
use crate::analysis::{DynModel, DynState};
use crate::codegen::{Compiled, FieldGroup, compile, first_paragraph, linearization_of};
use crate::equations::{EquationRoots, EquationText};
use crate::lagrange::{Differentiated, LinearizationMethod, Lowered, SymbolValues};
use crate::model::{
    ConstraintForceJacobians, ConstraintValues, LinearSystem, ModelError, OutputValues, ParamField,
    Structure,
};
use crate::symbolic::{SymbolKind, Tape};

/// Why a model file could not be read: where and what, as the macro would say it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct ModelFileError {
    /// The file.
    pub file: String,
    /// Line (1-based).
    pub line: usize,
    /// Column (1-based, in characters).
    pub column: usize,
    /// What is wrong.
    pub message: String,
    /// The offending line with a caret under the column.
    pub snippet: String,
}

impl ModelFileError {
    /// `FILE:LINE:COL: message`, the line and a caret; `FILE: message` without a position.
    fn render(&self) -> String {
        if self.line == 0 {
            format!("{}: {}", self.file, self.message)
        } else {
            format!(
                "{}:{}:{}: {}\n{}",
                self.file, self.line, self.column, self.message, self.snippet
            )
        }
    }

    fn new(file: &str, text: &str, line: usize, column: usize, message: String) -> Self {
        let source_line = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
        let snippet = format!("{source_line}\n{}^", " ".repeat(column.saturating_sub(1)));
        ModelFileError {
            file: file.to_string(),
            line,
            column,
            message,
            snippet,
        }
    }

    /// Every error of a `syn::Error` (the macro reports several at once), the first first.
    fn all(file: &str, text: &str, e: syn::Error) -> Vec<ModelFileError> {
        e.into_iter()
            .map(|e| {
                let start = e.span().start();
                ModelFileError::new(file, text, start.line, start.column + 1, e.to_string())
            })
            .collect()
    }
}

/// What a model file holds, derived once and shared by every model built from it.
struct Definition {
    lowered: Lowered,
    kinds: Vec<SymbolKind>,
    coordinates: Vec<String>,
    inputs: Vec<String>,
    parameters: Vec<String>,
    outputs: Vec<String>,
    parameter_fields: Vec<ParamField>,
    coordinate_fields: Vec<ParamField>,
    input_fields: Vec<ParamField>,
    output_fields: Vec<ParamField>,
    text: EquationText,
    structure: Structure,
}

/// A model read from a file: its definition and one parameter set.
#[derive(Clone)]
pub struct Interpreted {
    definition: Arc<Definition>,
    params: Vec<f64>,
    /// The tapes with the parameters folded in (rebuilt when they change).
    tapes: Arc<Tapes>,
}

/// A definition's tapes specialised to one parameter set.
struct Tapes {
    mass_and_forcing: Tape,
    forcing: Tape,
    input_forces: Tape,
    /// `None`: differentiated at run time from `mass_and_forcing` and `input_forces`.
    linearization: Option<Tape>,
    constraints: Tape,
    constraint_forces: Tape,
    outputs: Tape,
    output_jacobians: Tape,
    rest: Tape,
}

impl Tapes {
    /// Every tape of `d` with the parameters `params` folded in: what depends on them alone
    /// is computed once here instead of at every evaluation.
    fn new(d: &Definition, params: &[f64]) -> Tapes {
        let fixed = |s: crate::symbolic::Sym| matches!(d.kinds[s.index()], SymbolKind::Param(_));
        let value = |s: crate::symbolic::Sym| match d.kinds[s.index()] {
            SymbolKind::Param(i) => params[i],
            _ => 0.0,
        };
        let l = &d.lowered;
        let fold = |t: &Tape| t.specialized(&fixed, &value);
        Tapes {
            mass_and_forcing: fold(&l.mass_and_forcing),
            forcing: fold(&l.forcing),
            input_forces: fold(&l.input_forces),
            linearization: l.linearization.as_ref().map(fold),
            constraints: fold(&l.constraints),
            constraint_forces: fold(&l.constraint_forces),
            outputs: fold(&l.outputs),
            output_jacobians: fold(&l.output_jacobians),
            rest: fold(&l.rest),
        }
    }
}

/// A model file read: the model's name, documentation, presets and a builder.
#[derive(Clone)]
pub struct ModelFile {
    /// The module's name.
    pub name: String,
    /// The module's documentation (Markdown): its title first.
    pub doc: String,
    /// The `#[preset]` parameter sets, in the order written (the first is the default).
    pub presets: Vec<(String, Vec<f64>)>,
    definition: Arc<Definition>,
}

impl ModelFile {
    /// Reads and derives the `#[lagrangian]` module of `path` (the attribute may be left out
    /// when the file holds one module).
    pub fn read(path: &Path) -> Result<ModelFile, Vec<ModelFileError>> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            vec![ModelFileError {
                file: file.clone(),
                line: 0,
                column: 0,
                message: format!("cannot read the model file: {e}"),
                snippet: String::new(),
            }]
        })?;
        ModelFile::parse(&file, &text)
    }

    /// [`ModelFile::read`] on `text`, named `file` in errors.
    pub fn parse(file: &str, text: &str) -> Result<ModelFile, Vec<ModelFileError>> {
        let errors = |e: syn::Error| ModelFileError::all(file, text, e);
        let parsed = syn::parse_file(text).map_err(errors)?;
        let modules: Vec<&syn::ItemMod> = parsed
            .items
            .iter()
            .filter_map(|i| match i {
                syn::Item::Mod(m) if m.content.is_some() => Some(m),
                _ => None,
            })
            .collect();
        let marked: Vec<&&syn::ItemMod> = modules
            .iter()
            .filter(|m| m.attrs.iter().any(|a| a.path().is_ident("lagrangian")))
            .collect();
        let module = match (marked.as_slice(), modules.as_slice()) {
            ([m], _) => **m,
            ([], [m]) => *m,
            _ => {
                return Err(vec![ModelFileError::new(
                    file,
                    text,
                    1,
                    1,
                    format!(
                        "a model file holds one `#[lagrangian]` module (found {} modules, {} marked)",
                        modules.len(),
                        marked.len()
                    ),
                )]);
            }
        };
        let linearization = linearization_of(module).map_err(errors)?;
        let mut compiled = compile(module).map_err(errors)?;
        let doc = compiled.source.doc.clone();
        let presets = compiled.presets.clone();
        let name = module.ident.to_string();
        let definition = Arc::new(Definition::new(&mut compiled, linearization));
        Ok(ModelFile {
            name,
            doc,
            presets,
            definition,
        })
    }

    /// The model with the parameters of `preset` (`None`: no such preset).
    pub fn build(&self, preset: &str) -> Option<Interpreted> {
        let (_, values) = self.presets.iter().find(|(n, _)| n == preset)?;
        Some(Interpreted {
            definition: self.definition.clone(),
            params: values.clone(),
            tapes: Arc::new(Tapes::new(&self.definition, values)),
        })
    }

    /// Whether the model's linearisation is evaluated from its symbolic Jacobians (`true`) or
    /// differentiated from its tapes at run time (see
    /// [`LinearizationMethod`]).
    pub fn symbolic_linearization(&self) -> bool {
        self.definition.lowered.linearization.is_some()
    }

    /// The model's title: the first paragraph of its documentation.
    pub fn title(&self) -> String {
        first_paragraph(&self.doc)
    }
}

impl Definition {
    fn new(c: &mut Compiled, linearization: LinearizationMethod) -> Definition {
        let lowered = Lowered::build(&mut c.system, &c.equations, &c.rest, linearization);
        let shown = c.equations.presented(&mut c.system.arena);
        let text = EquationText::write(
            &c.system.arena,
            &EquationRoots {
                energies: [c.system.kinetic, c.system.potential, c.system.dissipation],
                constraints: &c.system.constraints,
                outputs: &c.system.outputs,
                mass_matrix: &shown.mass,
                forcing: &shown.forcing,
                input_forces: &shown.input_forces,
            },
        );
        let kinds = c.system.arena.symbols().map(|(_, s)| s.kind).collect();
        let fields = |g: &FieldGroup, inherit: bool| -> Vec<ParamField> {
            g.documented(inherit)
                .into_iter()
                .map(|(name, len, doc)| ParamField {
                    name: name.into(),
                    len,
                    doc: doc.into(),
                })
                .collect()
        };
        let src = &c.source;
        let structure = Structure {
            constant_mass: lowered.constant_mass,
            diagonal_mass: lowered.diagonal_mass,
            linear: lowered.linear,
            piecewise: lowered.piecewise,
        };
        Definition {
            kinds,
            coordinates: src.coords.flat_names(),
            inputs: src.inputs.flat_names(),
            parameters: src.params.flat_names(),
            outputs: src.outputs.flat_names(),
            parameter_fields: fields(&src.params, false),
            coordinate_fields: fields(&src.coords, true),
            input_fields: fields(&src.inputs, true),
            output_fields: fields(&src.outputs, true),
            text,
            structure,
            lowered,
        }
    }
}

impl Interpreted {
    /// Runs `tape` at state `s` with accelerations `qdd` and multipliers `lambda`.
    fn run(&self, tape: &Tape, s: &DynState, qdd: &[f64], lambda: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; tape.outputs.len()];
        self.run_into(tape, s, qdd, lambda, &mut out);
        out
    }

    /// The symbols' values at `s` with accelerations `qdd` and multipliers `lambda`.
    fn values<'a>(
        &'a self,
        s: &'a DynState,
        qdd: &'a [f64],
        lambda: &'a [f64],
    ) -> SymbolValues<'a> {
        SymbolValues {
            params: &self.params,
            t: s.t,
            q: &s.q,
            qd: &s.qd,
            qdd,
            u: &s.u,
            ud: &s.ud,
            udd: &s.udd,
            lambda,
        }
    }

    /// [`Interpreted::run`] into `out`, with the thread's scratch (no allocation once warm).
    fn run_into(&self, tape: &Tape, s: &DynState, qdd: &[f64], lambda: &[f64], out: &mut [f64]) {
        thread_local! {
            static SCRATCH: std::cell::RefCell<(Vec<f64>, Vec<f64>)> =
                const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
        }
        let d = &self.definition;
        SCRATCH.with(|cell| {
            let (values, scratch) = &mut *cell.borrow_mut();
            // Every symbol's value once, then plain loads.
            values.clear();
            let at = self.values(s, qdd, lambda);
            values.extend(d.kinds.iter().map(|&kind| at.of(kind)));
            let values = &*values;
            tape.eval_into(&|sym| values[sym.index()], scratch, out);
        });
    }

    fn check(&self, s: &DynState) -> Result<(), ModelError> {
        let l = &self.definition.lowered;
        for (what, got, expected) in [
            ("the coordinates", s.q.len(), l.n),
            ("the velocities", s.qd.len(), l.n),
            ("the inputs", s.u.len(), l.nu),
            ("the input rates", s.ud.len(), l.nu),
            ("the input accelerations", s.udd.len(), l.nu),
        ] {
            if got != expected {
                return Err(ModelError::WrongLength {
                    what,
                    expected,
                    got,
                });
            }
        }
        Ok(())
    }

    /// [`Interpreted::check`] and the accelerations' length.
    fn check_with(&self, s: &DynState, qdd: &[f64]) -> Result<(), ModelError> {
        self.check(s)?;
        let n = self.definition.lowered.n;
        if qdd.len() != n {
            return Err(ModelError::WrongLength {
                what: "the accelerations",
                expected: n,
                got: qdd.len(),
            });
        }
        Ok(())
    }
}

impl DynModel for Interpreted {
    fn dof(&self) -> usize {
        self.definition.lowered.n
    }
    fn input_count(&self) -> usize {
        self.definition.lowered.nu
    }
    fn coordinates(&self) -> Vec<&str> {
        self.definition
            .coordinates
            .iter()
            .map(String::as_str)
            .collect()
    }
    fn inputs(&self) -> Vec<&str> {
        self.definition.inputs.iter().map(String::as_str).collect()
    }
    fn parameters(&self) -> Vec<&str> {
        self.definition
            .parameters
            .iter()
            .map(String::as_str)
            .collect()
    }
    fn parameter_fields(&self) -> &[ParamField] {
        &self.definition.parameter_fields
    }
    fn coordinate_fields(&self) -> &[ParamField] {
        &self.definition.coordinate_fields
    }
    fn input_fields(&self) -> &[ParamField] {
        &self.definition.input_fields
    }
    fn outputs(&self) -> Vec<&str> {
        self.definition.outputs.iter().map(String::as_str).collect()
    }
    fn output_fields(&self) -> &[ParamField] {
        &self.definition.output_fields
    }
    fn output_values(
        &self,
        s: &DynState,
        qdd: &[f64],
        out: &mut OutputValues,
    ) -> Result<(), ModelError> {
        self.check(s)?;
        let ny = self.definition.lowered.ny;
        out.check(ny)?;
        let v = self.run(&self.tapes.outputs, s, qdd, &[]);
        out.y.copy_from_slice(&v[..ny]);
        out.yd.copy_from_slice(&v[ny..2 * ny]);
        out.ydd.copy_from_slice(&v[2 * ny..3 * ny]);
        Ok(())
    }
    fn output_jacobians(
        &self,
        s: &DynState,
        jac_q: &mut DMatrix<f64>,
        jac_u: &mut DMatrix<f64>,
    ) -> Result<(), ModelError> {
        self.check(s)?;
        let l = &self.definition.lowered;
        let (n, nu, ny) = (l.n, l.nu, l.ny);
        if jac_q.shape() != (ny, n) || jac_u.shape() != (ny, nu) {
            return Err(ModelError::WrongLength {
                what: "the output Jacobians (rows)",
                expected: ny,
                got: jac_q.nrows(),
            });
        }
        let v = self.run(&self.tapes.output_jacobians, s, &[], &[]);
        for i in 0..ny {
            for j in 0..n {
                jac_q[(i, j)] = v[i * n + j];
            }
            for j in 0..nu {
                jac_u[(i, j)] = v[ny * n + i * nu + j];
            }
        }
        Ok(())
    }
    fn parameter_values(&self) -> Vec<f64> {
        self.params.clone()
    }
    fn set_parameter_values(&mut self, values: &[f64]) -> Result<(), ModelError> {
        if values.len() != self.params.len() {
            return Err(ModelError::WrongLength {
                what: "the parameters",
                expected: self.params.len(),
                got: values.len(),
            });
        }
        self.params.copy_from_slice(values);
        self.tapes = Arc::new(Tapes::new(&self.definition, values));
        Ok(())
    }
    fn equations(&self) -> &EquationText {
        &self.definition.text
    }
    fn structure(&self) -> Structure {
        self.definition.structure
    }
    fn rest_guess(&self) -> Vec<f64> {
        let l = &self.definition.lowered;
        let s = DynState::zeros(l.n, l.nu);
        self.run(&self.tapes.rest, &s, &[], &[])
    }
    fn constraint_count(&self) -> usize {
        self.definition.lowered.k
    }
    fn massless(&self) -> &[usize] {
        &self.definition.lowered.massless
    }
    fn constraints(&self, s: &DynState, out: &mut ConstraintValues) -> Result<(), ModelError> {
        self.check(s)?;
        let l = &self.definition.lowered;
        let (k, n, nu) = (l.k, l.n, l.nu);
        out.check(k, n, nu)?;
        let v = self.run(&self.tapes.constraints, s, &[], &[]);
        let mut at = 0;
        let mut next = || {
            at += 1;
            v[at - 1]
        };
        for i in 0..k {
            out.phi[i] = next();
        }
        for i in 0..k {
            for j in 0..n {
                out.jac_q[(i, j)] = next();
            }
        }
        for i in 0..k {
            for j in 0..nu {
                out.jac_u[(i, j)] = next();
            }
        }
        for i in 0..k {
            out.rate[i] = next();
        }
        for i in 0..k {
            out.gamma[i] = next();
        }
        Ok(())
    }
    fn constraint_force_jacobians(
        &self,
        s: &DynState,
        lambda: &[f64],
        out: &mut ConstraintForceJacobians,
    ) -> Result<(), ModelError> {
        self.check(s)?;
        let l = &self.definition.lowered;
        let (k, n, nu) = (l.k, l.n, l.nu);
        out.check(n, nu)?;
        if lambda.len() != k {
            return Err(ModelError::WrongLength {
                what: "the multipliers",
                expected: k,
                got: lambda.len(),
            });
        }
        let v = self.run(&self.tapes.constraint_forces, s, &[], lambda);
        let mut at = 0;
        for (block, rows, cols) in [
            (&mut out.force_q, n, n),
            (&mut out.force_u, n, nu),
            (&mut out.input_q, nu, n),
            (&mut out.input_u, nu, nu),
        ] {
            for i in 0..rows {
                for j in 0..cols {
                    block[(i, j)] = v[at];
                    at += 1;
                }
            }
        }
        Ok(())
    }
    fn mass_and_forcing(
        &self,
        s: &DynState,
        m: &mut DMatrix<f64>,
        f: &mut DVector<f64>,
    ) -> Result<(), ModelError> {
        self.check(s)?;
        let l = &self.definition.lowered;
        if f.len() != l.n {
            return Err(ModelError::WrongLength {
                what: "the forcing",
                expected: l.n,
                got: f.len(),
            });
        }
        if m.shape() != (l.n, l.n) {
            *m = DMatrix::zeros(l.n, l.n);
        }
        thread_local! {
            static OUT: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        OUT.with(|cell| {
            let v = &mut *cell.borrow_mut();
            v.resize(self.tapes.mass_and_forcing.outputs.len(), 0.0);
            self.run_into(&self.tapes.mass_and_forcing, s, &[], &[], v);
            for i in 0..l.n {
                for j in 0..l.n {
                    m[(i, j)] = v[l.upper_index(i, j)];
                }
            }
            f.as_mut_slice().copy_from_slice(&v[l.upper_len()..]);
        });
        Ok(())
    }
    fn forcing(&self, s: &DynState, f: &mut [f64]) -> Result<(), ModelError> {
        self.check(s)?;
        let tape = &self.tapes.forcing;
        if f.len() != tape.outputs.len() {
            return Err(ModelError::WrongLength {
                what: "the forcing",
                expected: tape.outputs.len(),
                got: f.len(),
            });
        }
        self.run_into(tape, s, &[], &[], f);
        Ok(())
    }
    fn accelerations(&self, s: &DynState, qdd: &mut [f64]) -> Result<(), ModelError> {
        let l = &self.definition.lowered;
        if l.k > 0 || !l.massless.is_empty() {
            let a = crate::analysis::accelerations(self, s)?;
            return copy_out(&a.qdd, qdd, "the accelerations");
        }
        let mut m = DMatrix::zeros(l.n, l.n);
        let mut f = DVector::zeros(l.n);
        self.mass_and_forcing(s, &mut m, &mut f)?;
        crate::model::finite_forcing(f.as_slice(), s.t)?;
        // As the compiled model solves (`Lagrangian::accelerations`), so that the two agree
        // bit for bit: by the diagonal when the structure says M is diagonal, else by LDLᵀ.
        let solved = if self.structure().diagonal_mass {
            crate::spd::diagonal_solve_in(|i| m[(i, i)], f.as_mut_slice())
        } else {
            crate::spd::ldlt_solve_dynamic(&m, f.as_mut_slice())
        };
        if !solved {
            return Err(ModelError::MassNotPositiveDefinite { t: s.t });
        }
        copy_out(f.as_slice(), qdd, "the accelerations")
    }
    fn input_forces(&self, s: &DynState, qdd: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        self.check_with(s, qdd)?;
        let v = self.run(&self.tapes.input_forces, s, qdd, &[]);
        copy_out(&v, out, "the input forces")?;
        crate::analysis::subtract_input_reactions(self, s, qdd, out)
    }
    fn linearize(&self, s: &DynState, qdd: &[f64]) -> Result<LinearSystem, ModelError> {
        self.check_with(s, qdd)?;
        let l = &self.definition.lowered;
        let v = match &self.tapes.linearization {
            Some(tape) => self.run(tape, s, qdd, &[]),
            None => Differentiated {
                n: l.n,
                nu: l.nu,
                mass_and_forcing: self.tapes.mass_and_forcing.view(),
                input_forces: self.tapes.input_forces.view(),
                kinds: &self.definition.kinds,
            }
            .linearization(&self.values(s, qdd, &[])),
        };
        let lin = LinearSystem::from_layout(Dyn(l.n), Dyn(l.nu), &v);
        crate::analysis::linearize_with(self, s, qdd, lin)
    }
    fn boxed_clone(&self) -> Box<dyn DynModel> {
        Box::new(self.clone())
    }
}
