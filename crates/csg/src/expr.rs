//! Expressions over named solids: `outer - lumen`, `(a + b) & c`. Three operators, `+` union,
//! `-` difference, `&` intersection, of one precedence and left-associative, and parentheses;
//! a name is letters, digits and underscores. This is how a sections file combines its solids
//! into regions (AneuPy's MakeCut workflow), each operator evaluated by [`crate::boolean`].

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
        write!(f, "{} = {:?}: {}", self.field, self.text, self.problem)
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
    let e = p.expr()?;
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

    /// expr := term (op term)*, left-associative, one precedence for all three operators.
    fn expr(&mut self) -> Result<Expr, ExprError> {
        let mut e = self.term()?;
        loop {
            self.skip_space();
            let op = match self.peek() {
                Some('+') => Op::Union,
                Some('-') => Op::Difference,
                Some('&') => Op::Intersection,
                _ => return Ok(e),
            };
            self.at += 1;
            let rhs = self.term()?;
            e = Expr::Apply(Box::new(e), op, Box::new(rhs));
        }
    }

    /// term := name | "(" expr ")".
    fn term(&mut self) -> Result<Expr, ExprError> {
        self.skip_space();
        match self.peek() {
            Some('(') => {
                self.at += 1;
                let e = self.expr()?;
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
                    Some(i) => Ok(Expr::Solid(i)),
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
}
