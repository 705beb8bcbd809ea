//! Tokens of the scene language (report 5.1.1), lexed by logos.
//!
//! Keywords are case-insensitive and reserved. Numbers are parsed here so
//! that a value that overflows f64 (`1e400`) is reported where it stands.

use logos::Logos;

use super::color::{SHININESS_WORDS, SMOOTHNESS_WORDS};

/// The longest identifier or number accepted. Only ten characters of a
/// class name matter; a longer token is almost surely garbage.
pub const MAX_TOKEN_BYTES: usize = 256;
/// The longest string (an include path) accepted.
pub const MAX_STRING_BYTES: usize = 4096;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum LexErrorKind {
    #[default]
    UnexpectedCharacter,
    NonFiniteNumber,
    UnclosedComment,
    UnclosedString,
    TokenTooLong,
    /// `expr(...)` calls a function that is not one of [`crate::scene::time::FUNCTIONS`],
    /// or with the wrong number of arguments.
    UnknownFunction,
    /// `expr(...)` names something other than `t` or `pi`.
    UnknownName,
    /// A time function's value at the time of the parse is not finite.
    NonFiniteValue,
    /// A spline's key times do not increase strictly.
    KeysOutOfOrder,
    /// A `sequence` statement's word is not the one expected there.
    SequenceWord(&'static str),
    /// A `sequence` statement's number is out of its range.
    SequenceValue(&'static str),
}

/// A lexical error and where it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LexError {
    pub kind: LexErrorKind,
    pub span: crate::scene::ast::Span,
}

#[derive(Logos, Clone, Copy, Debug, PartialEq)]
#[logos(error = LexErrorKind)]
#[logos(skip r"[ \t\r\n\f]+")]
pub enum Token<'source> {
    /// A comment; `skip_comment` consumes it, so the parser never sees one.
    #[token("/*", skip_comment)]
    Comment,
    #[token("include", ignore(ascii_case))]
    Include,
    #[token("background", ignore(ascii_case))]
    Background,
    #[token("target", ignore(ascii_case))]
    Target,
    #[token("camera", ignore(ascii_case))]
    Camera,
    #[token("focal", ignore(ascii_case))]
    Focal,
    #[token("length", ignore(ascii_case))]
    Length,
    #[token("aperture", ignore(ascii_case))]
    Aperture,
    #[token("focus", ignore(ascii_case))]
    Focus,
    #[token("ambient", ignore(ascii_case))]
    Ambient,
    #[token("intensity", ignore(ascii_case))]
    Intensity,
    #[token("light", ignore(ascii_case))]
    Light,
    #[token("fill", ignore(ascii_case))]
    Fill,
    #[token("point", ignore(ascii_case))]
    Point,
    #[token("beam", ignore(ascii_case))]
    Beam,
    #[token("spot", ignore(ascii_case))]
    Spot,
    /// The rectangle light; the sphere light is spelt with the built-in
    /// class name `sphere`, an identifier, which stays one.
    #[token("rectangle", ignore(ascii_case))]
    Rectangle,
    #[token("toward", ignore(ascii_case))]
    Toward,
    #[token("at", ignore(ascii_case))]
    At,
    #[token("fog", ignore(ascii_case))]
    Fog,
    #[token("object", ignore(ascii_case))]
    Object,
    #[token("is", ignore(ascii_case))]
    Is,
    #[token("class", ignore(ascii_case))]
    Class,
    #[token("scale", ignore(ascii_case))]
    Scale,
    #[token("rotate", ignore(ascii_case))]
    Rotate,
    #[token("trans", ignore(ascii_case))]
    Trans,
    #[token("pure", ignore(ascii_case))]
    Pure,
    #[token("glossy", ignore(ascii_case))]
    Glossy,
    #[token("hsv", ignore(ascii_case))]
    Hsv,
    #[token("very", ignore(ascii_case))]
    Very,
    #[token("medium", ignore(ascii_case))]
    Medium,
    #[token("dark", ignore(ascii_case))]
    Dark,
    #[token("vivid", ignore(ascii_case))]
    Vivid,
    #[token("strong", ignore(ascii_case))]
    Strong,
    #[token("moderate", ignore(ascii_case))]
    Moderate,
    #[token("grayish", ignore(ascii_case))]
    Grayish,
    #[token("red", ignore(ascii_case))]
    Red,
    #[token("orange", ignore(ascii_case))]
    Orange,
    #[token("brown", ignore(ascii_case))]
    Brown,
    #[token("yellow", ignore(ascii_case))]
    Yellow,
    #[token("green", ignore(ascii_case))]
    Green,
    #[token("blue", ignore(ascii_case))]
    Blue,
    #[token("purple", ignore(ascii_case))]
    Purple,
    #[token("gray", ignore(ascii_case))]
    Gray,
    #[token("black", ignore(ascii_case))]
    Black,
    #[token("white", ignore(ascii_case))]
    White,
    #[token("spline", ignore(ascii_case))]
    Spline,
    #[token("expr", ignore(ascii_case))]
    Expr,
    #[token("sequence", ignore(ascii_case))]
    Sequence,
    #[token("shiniest", |_| ShininessWord("shiniest"), ignore(ascii_case))]
    #[token("shinier", |_| ShininessWord("shinier"), ignore(ascii_case))]
    #[token("shiny", |_| ShininessWord("shiny"), ignore(ascii_case))]
    #[token("dull", |_| ShininessWord("dull"), ignore(ascii_case))]
    #[token("duller", |_| ShininessWord("duller"), ignore(ascii_case))]
    #[token("dullest", |_| ShininessWord("dullest"), ignore(ascii_case))]
    Shininess(ShininessWord),
    #[token("smoothest", |_| SmoothnessWord("smoothest"), ignore(ascii_case))]
    #[token("smoother", |_| SmoothnessWord("smoother"), ignore(ascii_case))]
    #[token("smooth", |_| SmoothnessWord("smooth"), ignore(ascii_case))]
    #[token("rough", |_| SmoothnessWord("rough"), ignore(ascii_case))]
    #[token("rougher", |_| SmoothnessWord("rougher"), ignore(ascii_case))]
    #[token("roughest", |_| SmoothnessWord("roughest"), ignore(ascii_case))]
    Smoothness(SmoothnessWord),
    #[token("(")]
    LeftParen,
    #[token(")")]
    RightParen,
    #[token(",")]
    Comma,
    #[token("+")]
    Plus,
    #[token("-")]
    Minus,
    #[token("&")]
    Ampersand,
    #[token("*")]
    Star,
    #[token("/")]
    Slash,
    #[token("^")]
    Caret,
    #[token(":")]
    Colon,
    #[regex(r"([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?", parse_number)]
    Number(f64),
    #[regex(r#""[^"]*""#, |lex| { let s = lex.slice(); &s[1..s.len() - 1] })]
    String(&'source str),
    #[regex(r"[A-Za-z][A-Za-z0-9_]*")]
    Identifier(&'source str),
}

/// A shininess keyword, kept as its word for messages and the K_S table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShininessWord(pub &'static str);
/// A smoothness keyword, kept as its word for messages and the m table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothnessWord(pub &'static str);

/// Comments are `/* ... */`, not nested (conventions, "Language").
fn skip_comment<'source>(
    lexer: &mut logos::Lexer<'source, Token<'source>>,
) -> logos::FilterResult<(), LexErrorKind> {
    match lexer.remainder().find("*/") {
        Some(end) => {
            lexer.bump(end + 2);
            logos::FilterResult::Skip
        }
        None => logos::FilterResult::Error(LexErrorKind::UnclosedComment),
    }
}

fn parse_number<'source>(
    lexer: &mut logos::Lexer<'source, Token<'source>>,
) -> Result<f64, LexErrorKind> {
    if lexer.slice().len() > MAX_TOKEN_BYTES {
        return Err(LexErrorKind::TokenTooLong);
    }
    // The regex only admits valid float syntax, so parsing cannot fail;
    // overflow gives infinity, which the language does not allow.
    let value: f64 = lexer
        .slice()
        .parse()
        .map_err(|_| LexErrorKind::UnexpectedCharacter)?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(LexErrorKind::NonFiniteNumber)
    }
}

impl Token<'_> {
    /// How the token reads in an error message.
    pub fn describe(&self) -> String {
        match self {
            Token::Number(value) => format!("the number {value}"),
            Token::String(text) => format!("the string \"{}\"", abbreviate(text)),
            Token::Identifier(name) => format!("'{}'", abbreviate(name)),
            Token::Shininess(ShininessWord(word)) | Token::Smoothness(SmoothnessWord(word)) => {
                format!("the keyword '{word}'")
            }
            Token::LeftParen => "'('".into(),
            Token::RightParen => "')'".into(),
            Token::Comma => "','".into(),
            Token::Plus => "'+'".into(),
            Token::Minus => "'-'".into(),
            Token::Ampersand => "'&'".into(),
            Token::Star => "'*'".into(),
            Token::Slash => "'/'".into(),
            Token::Caret => "'^'".into(),
            Token::Colon => "':'".into(),
            keyword => format!("the keyword '{}'", keyword.keyword().unwrap_or("?")),
        }
    }

    /// The spelling of a keyword token, lower case.
    pub fn keyword(&self) -> Option<&'static str> {
        match self {
            Token::Shininess(ShininessWord(word)) | Token::Smoothness(SmoothnessWord(word)) => {
                Some(word)
            }
            _ => PLAIN_KEYWORDS
                .iter()
                .find(|(token, _)| token == self)
                .map(|&(_, word)| word),
        }
    }
}

/// The keywords that are a token each, with their spelling: the spelling
/// is written once, here, for messages and suggestions alike.
const PLAIN_KEYWORDS: [(Token<'static>, &str); 48] = [
    (Token::Include, "include"),
    (Token::Background, "background"),
    (Token::Target, "target"),
    (Token::Camera, "camera"),
    (Token::Focal, "focal"),
    (Token::Length, "length"),
    (Token::Aperture, "aperture"),
    (Token::Focus, "focus"),
    (Token::Ambient, "ambient"),
    (Token::Intensity, "intensity"),
    (Token::Light, "light"),
    (Token::Fill, "fill"),
    (Token::Point, "point"),
    (Token::Beam, "beam"),
    (Token::Spot, "spot"),
    (Token::Rectangle, "rectangle"),
    (Token::Toward, "toward"),
    (Token::At, "at"),
    (Token::Fog, "fog"),
    (Token::Object, "object"),
    (Token::Is, "is"),
    (Token::Class, "class"),
    (Token::Scale, "scale"),
    (Token::Rotate, "rotate"),
    (Token::Trans, "trans"),
    (Token::Pure, "pure"),
    (Token::Glossy, "glossy"),
    (Token::Hsv, "hsv"),
    (Token::Very, "very"),
    (Token::Medium, "medium"),
    (Token::Dark, "dark"),
    (Token::Vivid, "vivid"),
    (Token::Strong, "strong"),
    (Token::Moderate, "moderate"),
    (Token::Grayish, "grayish"),
    (Token::Red, "red"),
    (Token::Orange, "orange"),
    (Token::Brown, "brown"),
    (Token::Yellow, "yellow"),
    (Token::Green, "green"),
    (Token::Blue, "blue"),
    (Token::Purple, "purple"),
    (Token::Gray, "gray"),
    (Token::Black, "black"),
    (Token::White, "white"),
    (Token::Spline, "spline"),
    (Token::Expr, "expr"),
    (Token::Sequence, "sequence"),
];

/// Every keyword of the language, for "did you mean" suggestions.
pub fn keywords() -> impl Iterator<Item = &'static str> {
    PLAIN_KEYWORDS
        .into_iter()
        .map(|(_, word)| word)
        .chain(SHININESS_WORDS.map(|(word, _)| word))
        .chain(SMOOTHNESS_WORDS.map(|(word, _)| word))
}

/// Shortens a long token for display.
pub fn abbreviate(text: &str) -> String {
    const LIMIT: usize = 40;
    if text.chars().count() <= LIMIT {
        text.to_string()
    } else {
        let head: String = text.chars().take(LIMIT).collect();
        format!("{head}...")
    }
}

/// Tokens with their byte spans, in the form the parser takes. Lexical
/// errors are refined here: logos reports only "no token matches".
pub fn spanned_tokens(
    text: &str,
) -> impl Iterator<Item = Result<(usize, Token<'_>, usize), LexError>> + '_ {
    spanned_tokens_in(text, 0..text.len())
}

/// [`spanned_tokens`] of the part `range` of `text`, with spans in the
/// whole text; `range` must start where a token starts (or at 0), as the
/// whole text's lexing found, so that the part lexes to the same tokens.
pub fn spanned_tokens_in(
    text: &str,
    range: std::ops::Range<usize>,
) -> impl Iterator<Item = Result<(usize, Token<'_>, usize), LexError>> + '_ {
    let offset = range.start;
    Token::lexer(&text[range])
        .spanned()
        .map(move |(result, range)| {
            let span = crate::scene::ast::Span {
                start: offset + range.start,
                end: offset + range.end,
            };
            let token = result.map_err(|kind| LexError {
                kind: refine(text, span.start, kind),
                span,
            })?;
            let limit = if matches!(token, Token::String(_)) {
                MAX_STRING_BYTES
            } else {
                MAX_TOKEN_BYTES
            };
            if range.len() > limit {
                return Err(LexError {
                    kind: LexErrorKind::TokenTooLong,
                    span,
                });
            }
            Ok((span.start, token, span.end))
        })
}

fn refine(text: &str, start: usize, kind: LexErrorKind) -> LexErrorKind {
    if kind != LexErrorKind::UnexpectedCharacter {
        return kind;
    }
    let rest = &text[start..];
    if rest.starts_with("/*") {
        LexErrorKind::UnclosedComment
    } else if rest.starts_with('"') {
        LexErrorKind::UnclosedString
    } else {
        kind
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each keyword's spelling lexes, in any case, to a token that gives
    /// the spelling back: the table and the lexer's patterns agree.
    #[test]
    fn every_keyword_lexes_to_the_token_that_spells_it() {
        for word in keywords() {
            for text in [word.to_string(), word.to_ascii_uppercase()] {
                let mut lexer = Token::lexer(&text);
                let token = lexer.next().expect("a token").expect("a keyword");
                assert_eq!(token.keyword(), Some(word), "{text}");
                assert!(lexer.next().is_none(), "{text} is one token");
            }
        }
        assert_eq!(keywords().count(), 60);
    }
}
