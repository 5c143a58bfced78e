//! Expressions over named solids: `outer - lumen`, `(a + b) & c`. Three operators, `+` union,
//! `-` difference, `&` intersection, of one precedence and left-associative, and parentheses;
//! a name is letters, digits and underscores. This is how a sections file combines its solids
//! into regions (AneuPy's MakeCut workflow), each operator evaluated by [`crate::boolean`].
//!
//! Nothing here recurses without bound. Parentheses may nest [`MAX_NESTING`] deep (the parser
//! recurses once per level), and a run of one associative operator (`a + b + c + ...`, or of
//! `&`) is built as a balanced tree (`(a + b) + c` for three terms, as written; `(a + b) + (c + d)`
//! for four), so the tree of a union of n terms is log2 n deep; every other operator adds a
//! level, and a tree deeper than [`MAX_DEPTH`] is refused. Evaluation flattens each run again
//! ([`Expr::operands`]), so a union of many solids is one multi-way step
//! ([`crate::nary::union_all`]).

use crate::Op;
use std::fmt;

/// An expression: a solid (by its index in the names it was parsed against), or an operator
/// applied to two expressions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Expr {
    /// The solid of this index.
    Solid(usize),
    /// `a op b`.
    Apply(Box<Expr>, Op, Box<Expr>),
}

/// Why an expression does not parse: the text, and what was expected where (or the unknown
/// name, with the names there are). Its message starts with the field and the text.
/// Parentheses may nest at most this deep.
pub const MAX_NESTING: usize = 256;

/// The parse tree may be at most this deep (a run of unions or intersections counts log2 of its
/// length, every other operator one level).
pub const MAX_DEPTH: usize = 1000;

/// An expression's text longer than this is shortened in messages.
const SHOWN_CHARS: usize = 120;

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExprError {
    /// The field the expression is the value of (`regions.wall`).
    pub field: String,
    /// The expression's text.
    pub text: String,
    /// What is wrong, and how to fix it.
    pub problem: String,
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.text.chars().count();
        if n <= SHOWN_CHARS {
            return write!(f, "{} = {:?}: {}", self.field, self.text, self.problem);
        }
        let head: String = self.text.chars().take(SHOWN_CHARS / 2).collect();
        let tail: String = self.text.chars().skip(n - SHOWN_CHARS / 4).collect();
        write!(f, "{} = {:?} ... {:?} ({n} characters): {}", self.field, head, tail, self.problem)
    }
}

impl std::error::Error for ExprError {}

impl Expr {
    /// Fully parenthesised text over `names` (a key for caching evaluations, and what a report
    /// shows).
    pub fn text(&self, names: &[String]) -> String {
        match self {
            Expr::Solid(i) => names.get(*i).cloned().unwrap_or_else(|| format!("#{i}")),
            Expr::Apply(a, op, b) => {
                let sym = match op {
                    Op::Union => "+",
                    Op::Difference => "-",
                    Op::Intersection => "&",
                };
                format!("({} {sym} {})", a.text(names), b.text(names))
            }
        }
    }

    /// The operands of the run of `op` at the top of this expression, left to right: `[a, b, c]`
    /// of `a + b + c` (however the run is parenthesised), `[self]` when the top is another
    /// operator or a solid. Found with an explicit stack.
    pub fn operands(&self, op: Op) -> Vec<&Expr> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(e) = stack.pop() {
            match e {
                Expr::Apply(a, o, b) if *o == op => {
                    stack.push(b);
                    stack.push(a);
                }
                e => out.push(e),
            }
        }
        out
    }

    /// The start of a chain of differences, `b` of `b - r1 - r2`: the solid that bounds the
    /// region from outside (the whole expression when it is not a difference).
    pub fn base(&self) -> &Expr {
        match self {
            Expr::Apply(a, Op::Difference, _) => a.base(),
            e => e,
        }
    }

    /// This expression with its [`Expr::base`] replaced by `by`.
    pub fn with_base(&self, by: Expr) -> Expr {
        match self {
            Expr::Apply(a, Op::Difference, b) => Expr::Apply(Box::new(a.with_base(by)), Op::Difference, b.clone()),
            _ => by,
        }
    }
}

/// Whether `c` can be part of a solid's name.
pub fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Parses `text`, the value of the field `field`, over the solid names `solids`.
pub fn parse(text: &str, solids: &[String], field: &str) -> Result<Expr, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let mut p = Parser { chars: &chars, at: 0, solids, field, text };
    let (e, _) = p.expr(0)?;
    p.skip_space();
    match p.peek() {
        None => Ok(e),
        Some(')') => Err(p.fail("an unmatched \")\"")),
        Some(_) => Err(p.fail("an operator (+, -, &) or the end")),
    }
}

struct Parser<'a> {
    chars: &'a [char],
    at: usize,
    solids: &'a [String],
    field: &'a str,
    text: &'a str,
}

/// An expression and the depth of its tree.
type Parsed = (Expr, usize);

impl Parser<'_> {
    fn skip_space(&mut self) {
        while self.chars.get(self.at).is_some_and(|c| c.is_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.at).copied()
    }

    fn error(&self, problem: String) -> ExprError {
        ExprError { field: self.field.to_string(), text: self.text.to_string(), problem }
    }

    /// A syntax error saying what was expected where.
    fn fail(&self, expected: &str) -> ExprError {
        let place = match self.peek() {
            None => "at the end".to_string(),
            Some(c) => format!("at character {} ({c:?})", self.at + 1),
        };
        self.error(format!(
            "expected {expected} {place}; expressions combine solid names with + (union), - (difference), & (intersection) and parentheses"
        ))
    }

    /// `a op b`, refused past [`MAX_DEPTH`].
    fn apply(&self, (a, da): Parsed, op: Op, (b, db): Parsed) -> Result<Parsed, ExprError> {
        let depth = 1 + da.max(db);
        if depth > MAX_DEPTH {
            return Err(self.error(format!(
                "the expression is more than {MAX_DEPTH} operators deep at character {}; every difference, and every change of operator, adds a level (a run of + or & counts the log2 of its length): group the terms, e.g. a - (b + c + d) for a - b - c - d",
                self.at
            )));
        }
        Ok((Expr::Apply(Box::new(a), op, Box::new(b)), depth))
    }

    /// The balanced tree of a run of one associative operator, the left half the larger, so
    /// three terms give `(a op b) op c` as written left to right.
    fn balanced(&self, mut run: Vec<Parsed>, op: Op) -> Result<Parsed, ExprError> {
        if run.len() == 1 {
            return Ok(run.pop().expect("one term"));
        }
        let right = run.split_off(run.len().div_ceil(2));
        let (l, r) = (self.balanced(run, op)?, self.balanced(right, op)?);
        self.apply(l, op, r)
    }

    /// The accumulated terms of the current run, as one expression.
    fn close(&self, mut run: Vec<Parsed>, op: Option<Op>) -> Result<Parsed, ExprError> {
        match op {
            None => Ok(run.pop().expect("one term")),
            Some(op @ (Op::Union | Op::Intersection)) => self.balanced(run, op),
            Some(Op::Difference) => {
                let b = run.pop().expect("two terms");
                let a = run.pop().expect("two terms");
                self.apply(a, Op::Difference, b)
            }
        }
    }

    /// expr := term (op term)*, left-associative, one precedence for all three operators; a
    /// run of one associative operator is balanced (the same set, a shallower tree).
    fn expr(&mut self, nesting: usize) -> Result<Parsed, ExprError> {
        let first = self.term(nesting)?;
        let mut run = vec![first];
        let mut run_op: Option<Op> = None;
        loop {
            self.skip_space();
            let op = match self.peek() {
                Some('+') => Op::Union,
                Some('-') => Op::Difference,
                Some('&') => Op::Intersection,
                _ => return self.close(run, run_op),
            };
            self.at += 1;
            let rhs = self.term(nesting)?;
            if run_op == Some(op) && op != Op::Difference {
                run.push(rhs);
            } else {
                let acc = self.close(run, run_op)?;
                run = vec![acc, rhs];
                run_op = Some(op);
            }
        }
    }

    /// term := name | "(" expr ")".
    fn term(&mut self, nesting: usize) -> Result<Parsed, ExprError> {
        self.skip_space();
        match self.peek() {
            Some('(') => {
                if nesting >= MAX_NESTING {
                    return Err(self.error(format!(
                        "parentheses nest more than {MAX_NESTING} deep at character {}; remove the redundant ones",
                        self.at + 1
                    )));
                }
                self.at += 1;
                let e = self.expr(nesting + 1)?;
                self.skip_space();
                if self.peek() != Some(')') {
                    return Err(self.fail("\")\""));
                }
                self.at += 1;
                Ok(e)
            }
            Some(c) if is_name_char(c) => {
                let start = self.at;
                while self.peek().is_some_and(is_name_char) {
                    self.at += 1;
                }
                let name: String = self.chars[start..self.at].iter().collect();
                match self.solids.iter().position(|s| *s == name) {
                    Some(i) => Ok((Expr::Solid(i), 0)),
                    None => {
                        Err(self.error(format!("unknown solid {name:?}; the solids are {}", self.solids.join(", "))))
                    }
                }
            }
            _ => Err(self.fail("a solid name or \"(\"")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["outer", "lumen", "ilt_1"].map(String::from).to_vec()
    }

    fn p(text: &str) -> Result<Expr, ExprError> {
        parse(text, &names(), "regions.wall")
    }

    #[test]
    fn one_precedence_left_associative() {
        let e = p("outer - lumen & ilt_1").unwrap();
        assert_eq!(e.text(&names()), "((outer - lumen) & ilt_1)");
        let e = p(" outer-(lumen+ilt_1) ").unwrap();
        assert_eq!(e.text(&names()), "(outer - (lumen + ilt_1))");
        assert_eq!(p("lumen").unwrap(), Expr::Solid(1));
    }

    #[test]
    fn base_and_with_base_follow_the_difference_chain() {
        let e = p("outer - lumen - ilt_1").unwrap();
        assert_eq!(e.base(), &Expr::Solid(0));
        let by = p("outer & lumen").unwrap();
        assert_eq!(e.with_base(by).text(&names()), "(((outer & lumen) - lumen) - ilt_1)");
        // Not a difference: the whole expression is its base.
        let u = p("outer + lumen").unwrap();
        assert_eq!(u.base(), &u);
    }

    #[test]
    fn errors_name_the_field_the_text_and_the_place() {
        let e = p("outer - ").unwrap_err();
        assert_eq!(e.field, "regions.wall");
        assert!(e.to_string().starts_with("regions.wall = \"outer - \": expected a solid name"), "{e}");
        assert!(p("(outer - lumen").unwrap_err().problem.contains("expected \")\" at the end"));
        assert!(p("outer) ").unwrap_err().problem.contains("unmatched"));
        assert!(p("outer lumen").unwrap_err().problem.contains("at character 7"));
        let e = p("outer - media").unwrap_err();
        assert!(e.problem.contains("unknown solid \"media\"; the solids are outer, lumen, ilt_1"), "{e}");
        assert!(p("").is_err() && p("+").is_err() && p("outer * lumen").is_err());
    }

    #[test]
    fn runs_are_balanced_and_flatten_back() {
        let n = names();
        assert_eq!(p("outer + lumen + ilt_1").unwrap().text(&n), "((outer + lumen) + ilt_1)");
        let e = p("outer + lumen + ilt_1 + outer").unwrap();
        assert_eq!(e.text(&n), "((outer + lumen) + (ilt_1 + outer))");
        let ops: Vec<_> = e.operands(Op::Union).into_iter().cloned().collect();
        assert_eq!(ops, [0, 1, 2, 0].map(Expr::Solid));
        // A run after a difference continues from it; & is balanced as + is.
        let e = p("outer - lumen + ilt_1 + lumen & outer & ilt_1").unwrap();
        assert_eq!(e.text(&n), "(((((outer - lumen) + ilt_1) + lumen) & outer) & ilt_1)");
        assert_eq!(e.operands(Op::Intersection).len(), 3);
        assert_eq!(p("(outer + lumen) + ilt_1").unwrap().operands(Op::Union).len(), 3);
        // 100,000 terms: a tree 17 deep.
        let long = vec!["lumen"; 100_000].join(" + ");
        assert_eq!(p(&long).unwrap().operands(Op::Union).len(), 100_000);
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let deep = format!("{}lumen{}", "(".repeat(100_000), ")".repeat(100_000));
        let e = p(&deep).unwrap_err();
        assert!(e.problem.contains("parentheses nest more than 256 deep"), "{e}");
        // The message shows the text shortened.
        let shown = e.to_string();
        assert!(shown.len() < 600 && shown.contains("200005 characters"), "{shown}");
        let ok = format!("{}lumen{}", "(".repeat(256), ")".repeat(256));
        assert_eq!(p(&ok).unwrap(), Expr::Solid(1));
        // A chain of 2000 differences is 2000 deep: refused with how to regroup it.
        let chain = format!("outer{}", " - lumen".repeat(2000));
        assert!(p(&chain).unwrap_err().problem.contains("more than 1000 operators deep"));
        let chain = format!("outer{}", " - lumen".repeat(999));
        assert!(p(&chain).is_ok());
    }
}
