//! The scanner and recursive-descent parser of the function language, following
//! RADIANCE's grammar (language.BNR): `e1: e1 +|- e2`, `e2: e2 *|/ e3`, `e3: e4 ^ e3`,
//! `e4: +|- e5`, `e5: (e1) | ID | ID(args) | NUM | $N`. Unary minus binds tightest, so
//! `-2^2` is 4, as in RADIANCE. Comments are `{ ... }` and nest.

use super::ast::{BinOp, Expr, Ident, Pos, Statement};
use super::error::{LoadError, SourceLoc};

/// The context mark that qualifies names (`name`context`).
pub const CONTEXT_MARK: char = '`';

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Channel(u32),
    Punct(char),
    Eof,
}

struct Scanner<'a> {
    file: &'a str,
    chars: Vec<char>,
    at: usize,
    line: u32,
    column: u32,
}

fn is_id_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == CONTEXT_MARK
}

fn is_id_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == CONTEXT_MARK
}

impl<'a> Scanner<'a> {
    fn new(file: &'a str, text: &str, first_line: u32) -> Self {
        Scanner {
            file,
            chars: text.chars().collect(),
            at: 0,
            line: first_line,
            column: 1,
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.at).copied()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.chars.get(self.at).copied()?;
        self.at += 1;
        if c == '\n' {
            self.line += 1;
            self.column = 1;
        } else {
            self.column += 1;
        }
        Some(c)
    }

    fn pos(&self) -> Pos {
        Pos {
            line: self.line,
            column: self.column,
        }
    }

    fn error(&self, pos: Pos, message: impl Into<String>) -> LoadError {
        LoadError::Syntax {
            loc: SourceLoc {
                file: self.file.to_string(),
                line: pos.line,
                column: pos.column,
            },
            message: message.into(),
        }
    }

    /// Skips white space and (nested) brace comments.
    fn skip_blank(&mut self) -> Result<(), LoadError> {
        loop {
            match self.peek() {
                Some(c) if c.is_whitespace() => {
                    self.bump();
                }
                Some('{') => {
                    let start = self.pos();
                    let mut depth = 0usize;
                    loop {
                        match self.bump() {
                            Some('{') => depth += 1,
                            Some('}') => {
                                depth -= 1;
                                if depth == 0 {
                                    break;
                                }
                            }
                            Some(_) => {}
                            None => {
                                return Err(self.error(start, "unterminated comment: '}' expected"))
                            }
                        }
                    }
                }
                _ => return Ok(()),
            }
        }
    }

    fn next(&mut self) -> Result<(Tok, Pos), LoadError> {
        self.skip_blank()?;
        let pos = self.pos();
        let Some(c) = self.peek() else {
            return Ok((Tok::Eof, pos));
        };
        if is_id_start(c) {
            let mut s = String::new();
            while let Some(c) = self.peek().filter(|&c| is_id_char(c)) {
                s.push(c);
                self.bump();
            }
            return Ok((Tok::Ident(s), pos));
        }
        if c.is_ascii_digit() || c == '.' {
            return self.number(pos).map(|v| (Tok::Num(v), pos));
        }
        if c == '$' {
            self.bump();
            let mut n: u32 = 0;
            let mut any = false;
            while let Some(d) = self.peek().and_then(|c| c.to_digit(10)) {
                n = n.saturating_mul(10).saturating_add(d);
                any = true;
                self.bump();
            }
            if !any {
                return Err(self.error(pos, "channel number expected after '$'"));
            }
            return Ok((Tok::Channel(n), pos));
        }
        self.bump();
        Ok((Tok::Punct(c), pos))
    }

    fn number(&mut self, pos: Pos) -> Result<f64, LoadError> {
        let mut s = String::new();
        while let Some(c) = self.peek().filter(|c| c.is_ascii_digit()) {
            s.push(c);
            self.bump();
        }
        if self.peek() == Some('.') {
            s.push('.');
            self.bump();
            if s.len() == 1 && !self.peek().is_some_and(|c| c.is_ascii_digit()) {
                return Err(self.error(pos, "badly formed number"));
            }
            while let Some(c) = self.peek().filter(|c| c.is_ascii_digit()) {
                s.push(c);
                self.bump();
            }
        }
        if matches!(self.peek(), Some('e' | 'E')) {
            s.push('e');
            self.bump();
            if let Some(c @ ('+' | '-')) = self.peek() {
                s.push(c);
                self.bump();
            }
            if !self.peek().is_some_and(|c| c.is_ascii_digit()) {
                return Err(self.error(self.pos(), "missing exponent"));
            }
            while let Some(c) = self.peek().filter(|c| c.is_ascii_digit()) {
                s.push(c);
                self.bump();
            }
        }
        s.parse::<f64>()
            .map_err(|_| self.error(pos, format!("badly formed number \"{s}\"")))
    }
}

/// A parser with one token of lookahead.
pub struct Parser<'a> {
    scan: Scanner<'a>,
    tok: Tok,
    pos: Pos,
    allow_outputs: bool,
    /// Nesting of the expression being parsed, bounded so that deep input cannot
    /// exhaust the stack of the recursive compiler and evaluator.
    depth: usize,
}

/// Deepest expression nesting accepted (operator chains count one level per operator).
pub const MAX_NESTING: usize = 500;

fn describe(tok: &Tok) -> String {
    match tok {
        Tok::Num(v) => format!("number {v}"),
        Tok::Ident(s) => format!("name \"{s}\""),
        Tok::Channel(n) => format!("${n}"),
        Tok::Punct(c) => format!("'{c}'"),
        Tok::Eof => "end of input".to_string(),
    }
}

impl<'a> Parser<'a> {
    /// A parser over `text`, which came from `file` starting at `first_line`.
    /// `allow_outputs` permits `$N = expr;` statements (rcalc).
    pub fn new(
        file: &'a str,
        text: &str,
        first_line: u32,
        allow_outputs: bool,
    ) -> Result<Self, LoadError> {
        let mut scan = Scanner::new(file, text, first_line);
        let (tok, pos) = scan.next()?;
        Ok(Parser {
            scan,
            tok,
            pos,
            allow_outputs,
            depth: 0,
        })
    }

    fn advance(&mut self) -> Result<(), LoadError> {
        let (tok, pos) = self.scan.next()?;
        self.tok = tok;
        self.pos = pos;
        Ok(())
    }

    fn expected(&self, what: &str) -> LoadError {
        self.scan.error(
            self.pos,
            format!("{what} expected, found {}", describe(&self.tok)),
        )
    }

    fn expect_punct(&mut self, c: char) -> Result<(), LoadError> {
        if self.tok == Tok::Punct(c) {
            self.advance()
        } else {
            Err(self.expected(&format!("'{c}'")))
        }
    }

    /// Parses every statement up to the end of input.
    pub fn statements(mut self) -> Result<Vec<Statement>, LoadError> {
        let mut out = Vec::new();
        loop {
            match self.tok {
                Tok::Eof => return Ok(out),
                Tok::Punct(';') => {
                    self.advance()?;
                    continue;
                }
                _ => {}
            }
            out.push(self.statement()?);
            match self.tok {
                Tok::Eof => return Ok(out),
                Tok::Punct(';') => self.advance()?,
                _ => return Err(self.expected("';'")),
            }
        }
    }

    /// Parses one whole expression (the remaining input must be empty).
    pub fn whole_expression(mut self) -> Result<Expr, LoadError> {
        let e = self.e1()?;
        if self.tok != Tok::Eof {
            return Err(self.expected("end of expression"));
        }
        Ok(e)
    }

    fn statement(&mut self) -> Result<Statement, LoadError> {
        let pos = self.pos;
        match self.tok.clone() {
            Tok::Channel(n) if self.allow_outputs => {
                self.advance()?;
                self.expect_punct('=')?;
                let body = self.e1()?;
                Ok(Statement::Output {
                    channel: n,
                    body,
                    pos,
                })
            }
            Tok::Ident(text) => {
                self.advance()?;
                let name = Ident { text, pos };
                let mut params = Vec::new();
                if self.tok == Tok::Punct('(') {
                    loop {
                        self.advance()?;
                        match self.tok.clone() {
                            Tok::Ident(p) if !p.contains(CONTEXT_MARK) => {
                                params.push(Ident {
                                    text: p,
                                    pos: self.pos,
                                });
                                self.advance()?;
                            }
                            _ => return Err(self.expected("parameter name")),
                        }
                        if self.tok != Tok::Punct(',') {
                            break;
                        }
                    }
                    self.expect_punct(')')?;
                }
                let constant = match self.tok {
                    Tok::Punct('=') => false,
                    Tok::Punct(':') => true,
                    _ => return Err(self.expected("'=' or ':'")),
                };
                self.advance()?;
                let body = self.e1()?;
                Ok(Statement::Definition {
                    name,
                    params,
                    constant,
                    body,
                })
            }
            _ => Err(self.expected("definition (name = expression)")),
        }
    }

    fn deeper(&mut self) -> Result<(), LoadError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.scan.error(
                self.pos,
                format!("expression nested more than {MAX_NESTING} levels deep"),
            ));
        }
        Ok(())
    }

    fn e1(&mut self) -> Result<Expr, LoadError> {
        self.left_assoc(Self::e2, |t| match t {
            Tok::Punct('+') => Some(BinOp::Add),
            Tok::Punct('-') => Some(BinOp::Sub),
            _ => None,
        })
    }

    fn e2(&mut self) -> Result<Expr, LoadError> {
        self.left_assoc(Self::e3, |t| match t {
            Tok::Punct('*') => Some(BinOp::Mul),
            Tok::Punct('/') => Some(BinOp::Div),
            _ => None,
        })
    }

    /// A left-associative chain `operand (op operand)*` of the operators `op_of` names; each
    /// link counts as one nesting level while the chain is read.
    fn left_assoc(
        &mut self,
        operand: fn(&mut Self) -> Result<Expr, LoadError>,
        op_of: fn(&Tok) -> Option<BinOp>,
    ) -> Result<Expr, LoadError> {
        let mut left = operand(self)?;
        let mut chain = 0;
        while let Some(op) = op_of(&self.tok) {
            self.deeper()?;
            chain += 1;
            self.advance()?;
            let right = operand(self)?;
            left = Expr::Binary(op, Box::new(left), Box::new(right));
        }
        self.depth -= chain;
        Ok(left)
    }

    fn e3(&mut self) -> Result<Expr, LoadError> {
        let base = self.e4()?;
        if self.tok == Tok::Punct('^') {
            self.deeper()?;
            self.advance()?;
            let exp = self.e3()?;
            self.depth -= 1;
            return Ok(Expr::Binary(BinOp::Pow, Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn e4(&mut self) -> Result<Expr, LoadError> {
        match self.tok {
            Tok::Punct('-') => {
                self.advance()?;
                Ok(match self.e5()? {
                    Expr::Num(v) => Expr::Num(-v),
                    Expr::Neg(inner) => *inner,
                    e => Expr::Neg(Box::new(e)),
                })
            }
            Tok::Punct('+') => {
                self.advance()?;
                self.e5()
            }
            _ => self.e5(),
        }
    }

    fn e5(&mut self) -> Result<Expr, LoadError> {
        let pos = self.pos;
        match self.tok.clone() {
            Tok::Punct('(') => {
                self.deeper()?;
                self.advance()?;
                let e = self.e1()?;
                self.expect_punct(')')?;
                self.depth -= 1;
                Ok(e)
            }
            Tok::Num(v) => {
                self.advance()?;
                Ok(Expr::Num(v))
            }
            Tok::Channel(n) => {
                self.advance()?;
                Ok(Expr::Channel(n, pos))
            }
            Tok::Ident(text) => {
                self.advance()?;
                let id = Ident { text, pos };
                if self.tok != Tok::Punct('(') {
                    return Ok(Expr::Name(id));
                }
                self.deeper()?;
                let mut args = Vec::new();
                loop {
                    self.advance()?;
                    args.push(self.e1()?);
                    if self.tok != Tok::Punct(',') {
                        break;
                    }
                }
                self.expect_punct(')')?;
                self.depth -= 1;
                Ok(Expr::Call(id, args))
            }
            _ => Err(self.expected("expression")),
        }
    }
}

/// Parses a whole function file (or `-e` text).
pub fn parse_statements(
    file: &str,
    text: &str,
    allow_outputs: bool,
) -> Result<Vec<Statement>, LoadError> {
    Parser::new(file, text, 1, allow_outputs)?.statements()
}

/// Parses one expression, e.g. a pattern's argument in a scene file.
pub fn parse_expression(file: &str, text: &str) -> Result<Expr, LoadError> {
    Parser::new(file, text, 1, false)?.whole_expression()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num(v: f64) -> Box<Expr> {
        Box::new(Expr::Num(v))
    }

    #[test]
    fn power_is_right_associative_and_unary_minus_binds_tightest() {
        let e = parse_expression("t", "2^3^2").unwrap();
        assert_eq!(
            e,
            Expr::Binary(
                BinOp::Pow,
                num(2.0),
                Box::new(Expr::Binary(BinOp::Pow, num(3.0), num(2.0)))
            )
        );
        let e = parse_expression("t", "-2^2").unwrap();
        assert_eq!(e, Expr::Binary(BinOp::Pow, num(-2.0), num(2.0)));
    }

    #[test]
    fn nested_comments_and_statements() {
        let s = parse_statements(
            "f.cal",
            "{ a {nested} }\nx = 1;; f(a,b) : a*b; $1 = 2",
            true,
        )
        .unwrap();
        assert_eq!(s.len(), 3);
        match &s[1] {
            Statement::Definition {
                name,
                params,
                constant,
                ..
            } => {
                assert_eq!(name.text, "f");
                assert_eq!(params.len(), 2);
                assert!(*constant);
                assert_eq!(name.pos, Pos { line: 2, column: 9 });
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn syntax_errors_name_file_line_column_and_expectation() {
        let e = parse_statements("bad.cal", "x = 1;\ny = (2 + 3;\n", false).unwrap_err();
        assert_eq!(
            e.to_string(),
            "bad.cal:2:11: syntax error: ')' expected, found ';'"
        );
        let e = parse_statements("bad.cal", "x 1;", false).unwrap_err();
        assert!(e.to_string().contains("bad.cal:1:3") && e.to_string().contains("'=' or ':'"));
        let e = parse_statements("bad.cal", "$1 = 2;", false).unwrap_err();
        assert!(e.to_string().contains("definition"), "{e}");
        let e = parse_statements("bad.cal", "x = 1 {open", false).unwrap_err();
        assert!(e.to_string().contains("unterminated comment"), "{e}");
        let e = parse_expression("e", "--x").unwrap_err();
        assert!(e.to_string().contains("expression expected"), "{e}");
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!("{}1{}", "(".repeat(600), ")".repeat(600));
        let e = parse_expression("deep", &deep).unwrap_err();
        assert!(e.to_string().contains("nested more than"), "{e}");
        let long = vec!["1"; 600].join("+");
        assert!(parse_expression("long", &long).is_err());
        let ok = vec!["1"; 400].join("+");
        assert!(parse_expression("ok", &ok).is_ok());
        // Depth is restored after each subexpression: many shallow statements are fine.
        let many = "x = (1+2)*(3+4);\n".repeat(3000);
        assert!(parse_statements("many", &many, false).is_ok());
    }

    #[test]
    fn names_take_dots_digits_and_context_marks() {
        let e = parse_expression("t", "V.W + x_rand`local + `A_ + 1.5e-3").unwrap();
        let mut names = Vec::new();
        fn walk(e: &Expr, out: &mut Vec<String>) {
            match e {
                Expr::Name(i) => out.push(i.text.clone()),
                Expr::Binary(_, a, b) => {
                    walk(a, out);
                    walk(b, out);
                }
                _ => {}
            }
        }
        walk(&e, &mut names);
        assert_eq!(names, vec!["V.W", "x_rand`local", "`A_"]);
    }
}
