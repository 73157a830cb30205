//! The formula language of OpenSim's `ExpressionBasedCoordinateForce`: a generalized force as
//! an expression in the coordinate `q` and its speed `qdot`, e.g. the UPAT eye's passive
//! tissue `-0.002225*q - 34.5297e-4*q^3 - 0.002*qdot`.
//!
//! Grammar (Lepton's, the parser OpenSim uses, for the parts models use): numbers, `q`,
//! `qdot`, `pi`, `+ - * / ^` with the usual precedence (`^` right-associative and above unary
//! minus, so `-q^2` is `-(q^2)`), parentheses, and the functions `sin cos tan asin acos atan
//! sinh cosh tanh exp log sqrt abs square cube min max`.
//!
//! ```
//! use musculoskeletal::expression::Expression;
//! let e = Expression::parse("-0.002225*q - 34.5297e-4*q^3 - 0.002*qdot")?;
//! let (q, qdot) = (0.1, 2.0);
//! let expect = -0.002225 * q - 34.5297e-4 * q * q * q - 0.002 * qdot;
//! assert!((e.eval(q, qdot) - expect).abs() < 1e-18);
//! # Ok::<(), musculoskeletal::MusculoskeletalError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{MusculoskeletalError, Result};

/// A parsed expression (kept with its source text, which is what serde stores).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Expression {
    text: String,
    root: Node,
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Number(f64),
    Q,
    Qdot,
    Neg(Box<Node>),
    Binary(Op, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Log,
    Sqrt,
    Abs,
    Square,
    Cube,
    Min,
    Max,
}

impl Func {
    fn from_name(s: &str) -> Option<(Func, usize)> {
        use Func::*;
        Some(match s {
            "sin" => (Sin, 1),
            "cos" => (Cos, 1),
            "tan" => (Tan, 1),
            "asin" => (Asin, 1),
            "acos" => (Acos, 1),
            "atan" => (Atan, 1),
            "sinh" => (Sinh, 1),
            "cosh" => (Cosh, 1),
            "tanh" => (Tanh, 1),
            "exp" => (Exp, 1),
            "log" => (Log, 1),
            "sqrt" => (Sqrt, 1),
            "abs" => (Abs, 1),
            "square" => (Square, 1),
            "cube" => (Cube, 1),
            "min" => (Min, 2),
            "max" => (Max, 2),
            _ => return None,
        })
    }
}

impl Expression {
    /// Parses `text`; errors give the character position.
    pub fn parse(text: &str) -> Result<Expression> {
        let mut p = Parser {
            s: text.as_bytes(),
            i: 0,
            text,
            depth: 0,
        };
        let root = p.expr()?;
        p.ws();
        if p.i < p.s.len() {
            return Err(p.error("unexpected character"));
        }
        Ok(Expression {
            text: text.to_string(),
            root,
        })
    }

    /// The source text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Value at coordinate `q` and speed `qdot`.
    pub fn eval(&self, q: f64, qdot: f64) -> f64 {
        eval(&self.root, q, qdot)
    }
}

impl TryFrom<String> for Expression {
    type Error = MusculoskeletalError;
    fn try_from(s: String) -> Result<Expression> {
        Expression::parse(&s)
    }
}

impl From<Expression> for String {
    fn from(e: Expression) -> String {
        e.text
    }
}

fn eval(n: &Node, q: f64, qd: f64) -> f64 {
    match n {
        Node::Number(v) => *v,
        Node::Q => q,
        Node::Qdot => qd,
        Node::Neg(a) => -eval(a, q, qd),
        Node::Binary(op, a, b) => {
            let (x, y) = (eval(a, q, qd), eval(b, q, qd));
            match op {
                Op::Add => x + y,
                Op::Sub => x - y,
                Op::Mul => x * y,
                Op::Div => x / y,
                Op::Pow => {
                    // integer powers exactly (Lepton does the same)
                    if y.fract() == 0.0 && y.abs() <= 16.0 {
                        x.powi(y as i32)
                    } else {
                        x.powf(y)
                    }
                }
            }
        }
        Node::Call(f, args) => {
            let a = eval(&args[0], q, qd);
            use Func::*;
            match f {
                Sin => a.sin(),
                Cos => a.cos(),
                Tan => a.tan(),
                Asin => a.asin(),
                Acos => a.acos(),
                Atan => a.atan(),
                Sinh => a.sinh(),
                Cosh => a.cosh(),
                Tanh => a.tanh(),
                Exp => a.exp(),
                Log => a.ln(),
                Sqrt => a.sqrt(),
                Abs => a.abs(),
                Square => a * a,
                Cube => a * a * a,
                Min => a.min(eval(&args[1], q, qd)),
                Max => a.max(eval(&args[1], q, qd)),
            }
        }
    }
}

/// Deepest nesting of operations accepted (far beyond any model's formula): bounds the
/// recursion of the parser, of [`Expression::eval`] and of dropping the tree, so no input
/// overflows the stack. Every operator in a chain (`q+q+…`) counts as a level, as it does in
/// the tree.
const MAX_DEPTH: usize = 512;

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
    text: &'a str,
    /// Depth of the tree at the current position (parentheses, unary operators, powers,
    /// function calls and each operator of a chain), at most [`MAX_DEPTH`].
    depth: usize,
}

impl Parser<'_> {
    fn error(&self, message: &str) -> MusculoskeletalError {
        MusculoskeletalError::Expression {
            expression: self.text.to_string(),
            position: self.i,
            message: message.to_string(),
        }
    }

    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }

    /// One level deeper, or an error beyond [`MAX_DEPTH`].
    fn deeper(&mut self) -> Result<()> {
        if self.depth >= MAX_DEPTH {
            return Err(self.error(&format!("nested more than {MAX_DEPTH} levels deep")));
        }
        self.depth += 1;
        Ok(())
    }

    fn expr(&mut self) -> Result<Node> {
        let base = self.depth;
        let mut lhs = self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.deeper()?;
            self.i += 1;
            let rhs = self.term()?;
            let op = if c == b'+' { Op::Add } else { Op::Sub };
            lhs = Node::Binary(op, Box::new(lhs), Box::new(rhs));
        }
        self.depth = base;
        Ok(lhs)
    }

    fn term(&mut self) -> Result<Node> {
        let base = self.depth;
        let mut lhs = self.unary()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.deeper()?;
            self.i += 1;
            let rhs = self.unary()?;
            let op = if c == b'*' { Op::Mul } else { Op::Div };
            lhs = Node::Binary(op, Box::new(lhs), Box::new(rhs));
        }
        self.depth = base;
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Node> {
        self.deeper()?;
        let node = self.unary_inner()?;
        self.depth -= 1;
        Ok(node)
    }

    fn unary_inner(&mut self) -> Result<Node> {
        match self.peek() {
            Some(b'-') => {
                self.i += 1;
                Ok(Node::Neg(Box::new(self.unary()?)))
            }
            Some(b'+') => {
                self.i += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Node> {
        let base = self.atom()?;
        if self.peek() == Some(b'^') {
            self.i += 1;
            let exp = self.unary()?; // right-associative, allows 2^-1
            return Ok(Node::Binary(Op::Pow, Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Node> {
        match self.peek() {
            None => Err(self.error("unexpected end of expression")),
            Some(b'(') => {
                self.i += 1;
                let e = self.expr()?;
                if self.peek() != Some(b')') {
                    return Err(self.error("expected `)`"));
                }
                self.i += 1;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
                {
                    self.i += 1;
                }
                let name = &self.text[start..self.i];
                match name {
                    "q" => return Ok(Node::Q),
                    "qdot" => return Ok(Node::Qdot),
                    "pi" => return Ok(Node::Number(std::f64::consts::PI)),
                    _ => {}
                }
                let Some((f, arity)) = Func::from_name(name) else {
                    self.i = start;
                    return Err(
                        self.error(&format!("unknown name `{name}` (variables are q and qdot)"))
                    );
                };
                if self.peek() != Some(b'(') {
                    return Err(self.error("expected `(` after a function name"));
                }
                self.i += 1;
                let mut args = vec![self.expr()?];
                while self.peek() == Some(b',') {
                    self.i += 1;
                    args.push(self.expr()?);
                }
                if self.peek() != Some(b')') {
                    return Err(self.error("expected `)`"));
                }
                self.i += 1;
                if args.len() != arity {
                    return Err(self.error(&format!(
                        "`{name}` takes {arity} argument(s), found {}",
                        args.len()
                    )));
                }
                Ok(Node::Call(f, args))
            }
            Some(_) => Err(self.error("unexpected character")),
        }
    }

    fn number(&mut self) -> Result<Node> {
        let start = self.i;
        let s = self.s;
        while self.i < s.len() && (s[self.i].is_ascii_digit() || s[self.i] == b'.') {
            self.i += 1;
        }
        if self.i < s.len() && (s[self.i] == b'e' || s[self.i] == b'E') {
            let save = self.i;
            self.i += 1;
            if self.i < s.len() && (s[self.i] == b'+' || s[self.i] == b'-') {
                self.i += 1;
            }
            if self.i < s.len() && s[self.i].is_ascii_digit() {
                while self.i < s.len() && s[self.i].is_ascii_digit() {
                    self.i += 1;
                }
            } else {
                self.i = save;
            }
        }
        self.text[start..self.i]
            .parse()
            .map(Node::Number)
            .map_err(|_| {
                self.i = start;
                self.error("malformed number")
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn precedence_and_functions() {
        let v = |s: &str| Expression::parse(s).unwrap().eval(2.0, 3.0);
        assert_eq!(v("1 + 2*3"), 7.0);
        assert_eq!(v("-q^2"), -4.0);
        assert_eq!(v("2^3^2"), 512.0);
        assert_eq!(v("(q+qdot)/5"), 1.0);
        assert_eq!(v("max(q, qdot) - min(q, qdot)"), 1.0);
        assert_eq!(v("1.5e1 + 2E-1"), 15.2);
        assert!((v("sin(pi/2)") - 1.0).abs() < 1e-15);
        assert_eq!(v("square(qdot) + cube(q)"), 17.0);
    }

    #[test]
    fn errors_give_positions() {
        for (s, pos) in [
            ("q +", 3),
            ("q * x", 4),
            ("sin q", 4),
            ("(q", 2),
            ("q $", 2),
        ] {
            match Expression::parse(s) {
                Err(MusculoskeletalError::Expression { position, .. }) => {
                    assert_eq!(position, pos, "{s}")
                }
                other => panic!("{s}: {other:?}"),
            }
        }
    }

    #[test]
    fn serde_keeps_the_text() {
        let e = Expression::parse("-0.002*qdot").unwrap();
        let j = serde_json::to_string(&e).unwrap();
        assert_eq!(j, "\"-0.002*qdot\"");
        let back: Expression = serde_json::from_str(&j).unwrap();
        assert_eq!(back, e);
        assert!(serde_json::from_str::<Expression>("\"q +\"").is_err());
    }
}
