//! Parsing one source file into statements, and turning the parser's
//! complaints into messages a person can act on.

use lalrpop_util::ParseError;

use super::ast::Statement;
use super::error::SceneError;
use rayon::prelude::*;

use super::lexer::{
    keywords, spanned_tokens, spanned_tokens_in, LexError, LexErrorKind, Token, MAX_STRING_BYTES,
    MAX_TOKEN_BYTES,
};
use super::source::SourceFile;
use super::time::TimeContext;

lalrpop_util::lalrpop_mod!(
    #[allow(
        clippy::all,
        clippy::pedantic,
        unused_qualifications,
        dead_code,
        unused_imports
    )]
    grammar,
    "/scene/grammar.rs"
);

/// Parentheses may nest this deep; deeper text is surely not a scene, and
/// every later stage walks trees recursively.
pub const MAX_NESTING: usize = 200;

/// What the parser hands each statement to, in order, as soon as it is
/// read (before the rest of the file is parsed).
pub trait StatementSink: Send {
    fn accept(&mut self, statement: Statement);
}

impl StatementSink for Vec<Statement> {
    fn accept(&mut self, statement: Statement) {
        self.push(statement);
    }
}

/// A sink that keeps nothing, for a parse wanted only for its error.
struct Discard;

impl StatementSink for Discard {
    fn accept(&mut self, _statement: Statement) {}
}

/// The statements of `source`, all of them.
pub fn parse_statements(source: &SourceFile) -> Result<Vec<Statement>, SceneError> {
    let mut statements = Vec::new();
    parse_statements_into(source, &mut statements, &TimeContext::default())?;
    Ok(statements)
}

/// A file is parsed in parts of about this many bytes, on every thread of
/// the pool, when it is at least twice as large; smaller ones in one go.
pub const PART_BYTES: usize = 1 << 18;
/// Parts parsed at once: the syntax trees held at any time are those of a
/// few megabytes of text, however large the file.
const PARTS_A_ROUND: usize = 8;

/// Parses `source`, giving each statement to `sink`, in order; the first
/// syntax error ends the parse (the sink has then had the statements
/// before it, and the error is the one a parse of the whole file gives).
///
/// A large file is cut before `object` and `class`, the words that only
/// ever start a statement, into parts that parse independently: a part
/// that parses is the same statements as it is within the whole file,
/// because its start is a statement's start. While the sink takes one
/// round of parts, the next round is parsed. Where a part fails, the text
/// from its start to the end of the file is parsed again as one, so that
/// the error is exactly the whole file's (a part's end of text, where the
/// file goes on, would be reported otherwise).
///
/// Time functions are evaluated at `time`, which notes whether there were any.
pub fn parse_statements_into(
    source: &SourceFile,
    sink: &mut dyn StatementSink,
    time: &TimeContext,
) -> Result<(), SceneError> {
    let cuts = check_nesting(source)?;
    if cuts.is_empty() {
        return parse_part(source, 0..source.text.len(), sink, time);
    }
    let starts: Vec<usize> = std::iter::once(0).chain(cuts).collect();
    let parts: Vec<std::ops::Range<usize>> = starts
        .iter()
        .zip(starts.iter().skip(1).chain([&source.text.len()]))
        .map(|(start, end)| *start..*end)
        .collect();
    let parse_round = |round: &[std::ops::Range<usize>]| -> Vec<Option<Vec<Statement>>> {
        round
            .par_iter()
            .map(|part| {
                let mut statements = Vec::new();
                parse_part(source, part.clone(), &mut statements, time)
                    .ok()
                    .map(|()| statements)
            })
            .collect()
    };
    let mut rounds = parts.chunks(PARTS_A_ROUND);
    let mut current = rounds.next().map(parse_round);
    let mut first = 0;
    while let Some(parsed) = current.take() {
        let count = parsed.len();
        let next = rounds.next();
        let (failed, following) = rayon::join(
            || {
                for (index, statements) in parsed.into_iter().enumerate() {
                    let Some(statements) = statements else {
                        return Some(first + index);
                    };
                    for statement in statements {
                        sink.accept(statement);
                    }
                }
                None
            },
            || next.map(parse_round),
        );
        if let Some(part) = failed {
            let rest = parts[part].start..source.text.len();
            return match parse_part(source, rest, &mut Discard, time) {
                Err(error) => Err(error),
                // Cannot be: the part alone fails, so does it followed by more.
                Ok(()) => parse_part(source, parts[part].clone(), &mut Discard, time),
            };
        }
        first += count;
        current = following;
    }
    Ok(())
}

/// Parses the statements in `range` of the source's text into `sink`.
fn parse_part(
    source: &SourceFile,
    range: std::ops::Range<usize>,
    sink: &mut dyn StatementSink,
    time: &TimeContext,
) -> Result<(), SceneError> {
    grammar::StatementsParser::new()
        .parse(sink, time, spanned_tokens_in(&source.text, range))
        .map_err(|error| describe_parse_error(source, error))
}

/// Checks that parentheses nest at most [`MAX_NESTING`] deep; gives where
/// the file can be cut into parts of at least [`PART_BYTES`] (before an
/// `object` or `class`), none for a file of less than twice that.
fn check_nesting(source: &SourceFile) -> Result<Vec<usize>, SceneError> {
    let mut depth = 0usize;
    let mut cuts = Vec::new();
    let mut part_start = 0;
    let cutting = source.text.len() >= 2 * PART_BYTES;
    for (start, token, _) in spanned_tokens(&source.text).map_while(Result::ok) {
        match token {
            Token::LeftParen => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(SceneError::new(
                        source.location(start),
                        format!("found a '(' nested {depth} deep, expected at most {MAX_NESTING} levels of parentheses"),
                    ));
                }
            }
            Token::RightParen => depth = depth.saturating_sub(1),
            Token::Object | Token::Class
                if cutting
                    && start - part_start >= PART_BYTES
                    && source.text.len() - start >= PART_BYTES =>
            {
                cuts.push(start);
                part_start = start;
            }
            _ => {}
        }
    }
    Ok(cuts)
}

fn describe_parse_error(
    source: &SourceFile,
    error: ParseError<usize, Token<'_>, LexError>,
) -> SceneError {
    match error {
        ParseError::User { error } => describe_lex_error(source, error),
        ParseError::UnrecognizedEof { location, expected } => {
            let mut message = format!(
                "found the end of the file, expected {}",
                describe_expected(&expected)
            );
            add_unclosed_parenthesis_note(source, source.text.len(), &expected, &mut message);
            SceneError::new(source.location(location), message)
        }
        ParseError::UnrecognizedToken {
            token: (start, token, _),
            expected,
        } => {
            let mut message = format!(
                "found {}, expected {}",
                token.describe(),
                describe_expected(&expected)
            );
            add_notes(source, start, &token, &expected, &mut message);
            SceneError::new(source.location(start), message)
        }
        ParseError::ExtraToken {
            token: (start, token, _),
        } => SceneError::new(
            source.location(start),
            format!("found {}, expected nothing more", token.describe()),
        ),
        ParseError::InvalidToken { location } => SceneError::new(
            source.location(location),
            "found a character that starts no token",
        ),
    }
}

fn describe_lex_error(source: &SourceFile, error: LexError) -> SceneError {
    let location = source.location_of(error.span);
    let text = source.slice(error.span);
    let message = match error.kind {
        LexErrorKind::UnexpectedCharacter => {
            let character = text.chars().next().unwrap_or('?');
            format!(
                "found the character {}, expected a token (a keyword, class name, number, string, \
                 or one of + - & ( ) ,)",
                describe_character(character)
            )
        }
        LexErrorKind::NonFiniteNumber => format!(
            "found the number {}, which is too large for a 64-bit float; expected a finite number",
            super::lexer::abbreviate(text)
        ),
        LexErrorKind::UnclosedComment => {
            "found a comment '/*' that is never closed, expected '*/'".into()
        }
        LexErrorKind::UnclosedString => {
            "found a string that is never closed, expected a closing '\"'".into()
        }
        LexErrorKind::TokenTooLong => {
            let limit = if text.starts_with('"') {
                MAX_STRING_BYTES
            } else {
                MAX_TOKEN_BYTES
            };
            format!(
                "found a token of {} bytes starting '{}', expected a token of at most {limit} bytes",
                text.len(),
                super::lexer::abbreviate(text)
            )
        }
        LexErrorKind::UnknownFunction => format!(
            "found the function '{}', expected one of {} (with {})",
            super::lexer::abbreviate(text),
            super::time::FUNCTIONS.map(|(name, _)| name).join(", "),
            "one argument each, two for min and max"
        ),
        LexErrorKind::UnknownName => format!(
            "found '{}' in an expression, expected t (the time in seconds), pi, a number or a function",
            super::lexer::abbreviate(text)
        ),
        LexErrorKind::NonFiniteValue => format!(
            "found {} whose value is not a finite number; expected a finite number",
            super::lexer::abbreviate(text)
        ),
        LexErrorKind::KeysOutOfOrder => format!(
            "found the key time {text}, not later than the key before it; expected key times that increase"
        ),
        LexErrorKind::SequenceWord(expected) => format!(
            "found '{}' in a sequence statement, expected '{expected}' (sequence frames F rate R [shutter S])",
            super::lexer::abbreviate(text)
        ),
        LexErrorKind::SequenceValue(expected) => {
            format!("found {text} in a sequence statement, expected {expected}")
        }
    };
    SceneError::new(location, message)
}

fn describe_character(character: char) -> String {
    if character.is_ascii_graphic() {
        format!("'{character}'")
    } else if character.is_control() || character.is_whitespace() || is_invisible(character) {
        format!(
            "U+{:04X} (a control or non-printing character)",
            character as u32
        )
    } else {
        format!("'{character}' (U+{:04X})", character as u32)
    }
}

/// Format characters that print as nothing (zero-width spaces, joiners,
/// direction marks, byte-order marks, variation selectors).
fn is_invisible(character: char) -> bool {
    matches!(
        character as u32,
        0x00AD | 0x034F | 0x061C | 0x180B..=0x180E | 0x200B..=0x200F | 0x202A..=0x202E
            | 0x2060..=0x206F | 0xFE00..=0xFE0F | 0xFEFF | 0xFFF0..=0xFFFB
    )
}

/// Names of terminals as the parser reports them, e.g. `"\"camera\""`.
fn terminal(name: &str) -> &str {
    name.trim_matches('"')
}

const STATEMENTS: [&str; 12] = [
    "include",
    "background",
    "target",
    "camera",
    "focal",
    "aperture",
    "focus",
    "ambient",
    "light",
    "fog",
    "object",
    "class",
];
const HUES: [&str; 10] = [
    "red", "orange", "brown", "yellow", "green", "blue", "purple", "gray", "black", "white",
];
const SATURATIONS: [&str; 4] = ["vivid", "strong", "moderate", "grayish"];
const VALUES: [&str; 4] = ["very", "light", "medium", "dark"];

/// Collapses the expected terminals into phrases: the full list of hue
/// words reads as "a hue name (...)", and so on.
fn describe_expected(expected: &[String]) -> String {
    let mut remaining: Vec<&str> = expected.iter().map(|name| terminal(name)).collect();
    // The forms of time (a number or point as `spline(...)` or `expr(...)`,
    // the `sequence` statement) go unnamed beside the rest, so that the
    // messages of scenes without time read as they did before time.
    if remaining
        .iter()
        .any(|name| !matches!(*name, "spline" | "expr" | "sequence"))
    {
        remaining.retain(|name| !matches!(*name, "spline" | "expr" | "sequence"));
    }
    let mut phrases: Vec<String> = Vec::new();
    let colour: Vec<&str> = ["hsv"]
        .into_iter()
        .chain(VALUES)
        .chain(SATURATIONS)
        .chain(HUES)
        .collect();
    let attribute: Vec<&str> = ["shininess", "smoothness", "pure", "glossy", "trans"]
        .into_iter()
        .chain(colour.iter().copied())
        .collect();
    let saturation_or_hue: Vec<&str> = SATURATIONS.into_iter().chain(HUES).collect();
    // After `light [fill]`: the sphere light is spelt with a class name.
    let light_kind: [&str; 5] = ["point", "beam", "spot", "identifier", "rectangle"];
    let groups: [(&[&str], String); 6] = [
        (&attribute, "an attribute (a shininess or smoothness word, 'pure', 'glossy', 'trans(...)' or a colour)".into()),
        (&light_kind, "a light type (point, beam, spot(concentration, angle), sphere(radius) or rectangle(width, height))".into()),
        (&colour, "a colour (hsv(h, s, v) or a colour name such as 'light moderate blue')".into()),
        (&saturation_or_hue, format!("a saturation name ({}) or a hue name ({})", SATURATIONS.join(", "), HUES.join(", "))),
        (&HUES, format!("a hue name ({})", HUES.join(", "))),
        (&STATEMENTS, "a statement (include, background, target, camera, focal length, aperture, focus, ambient, light, fog, object or class)".into()),
    ];
    for (members, phrase) in groups {
        if members.iter().all(|member| remaining.contains(member)) {
            remaining.retain(|name| !members.contains(name));
            phrases.push(phrase);
        }
    }
    for name in remaining {
        phrases.push(match name {
            "number" => "a number".into(),
            "identifier" => "a class name".into(),
            "string" => "a file name in double quotes".into(),
            "shininess" => {
                "a shininess word (shiniest, shinier, shiny, dull, duller, dullest)".into()
            }
            "smoothness" => {
                "a smoothness word (smoothest, smoother, smooth, rough, rougher, roughest)".into()
            }
            other => format!("'{other}'"),
        });
    }
    match phrases.len() {
        0 => "nothing more".into(),
        1 => phrases.remove(0),
        _ => {
            let last = phrases.pop().unwrap_or_default();
            format!("{} or {last}", phrases.join(", "))
        }
    }
}

fn add_notes(
    source: &SourceFile,
    start: usize,
    token: &Token<'_>,
    expected: &[String],
    message: &mut String,
) {
    let expects = |name: &str| expected.iter().any(|candidate| terminal(candidate) == name);
    if let Some(keyword) = token.keyword() {
        // After `light`, a class name is only the sphere light's `sphere`.
        if expects("identifier") && !expects("point") {
            message.push_str(&format!(
                "; '{keyword}' is a keyword, and keywords cannot be class names"
            ));
        }
    }
    if let Token::Identifier(name) = token {
        if let Some(suggestion) = closest_keyword(name) {
            message.push_str(&format!("; did you mean '{suggestion}'?"));
        }
    }
    if matches!(token, Token::Minus) && expects("number") {
        message.push_str("; a negative number is not allowed here");
    } else if matches!(token, Token::Plus) && expects("number") {
        message.push_str("; numbers take no '+' sign");
    } else if matches!(token, Token::Plus | Token::Minus | Token::Ampersand)
        && !expects("+")
        && expects("object")
    {
        message.push_str(
            "; a solid joins at most two primitives, so write deeper expressions with parentheses, \
             e.g. (a + b) + c",
        );
    }
    add_unclosed_parenthesis_note(source, start, expected, message);
}

fn add_unclosed_parenthesis_note(
    source: &SourceFile,
    end: usize,
    expected: &[String],
    message: &mut String,
) {
    if !expected.iter().any(|candidate| terminal(candidate) == ")") {
        return;
    }
    let mut open: Vec<usize> = Vec::new();
    for (start, token, _) in spanned_tokens(&source.text).map_while(Result::ok) {
        if start >= end {
            break;
        }
        match token {
            Token::LeftParen => open.push(start),
            Token::RightParen => {
                open.pop();
            }
            _ => {}
        }
    }
    if let Some(&unclosed) = open.last() {
        let (line, column) = source.line_column(unclosed);
        message.push_str(&format!(
            "; the '(' at line {line}, column {column} is not closed"
        ));
    }
}

/// The keyword an identifier was probably meant to be, if any is close.
pub fn closest_keyword(word: &str) -> Option<&'static str> {
    let lower = word.to_ascii_lowercase();
    if lower.len() < 3 {
        return None;
    }
    keywords()
        .map(|keyword| (edit_distance(&lower, keyword), keyword))
        .filter(|&(distance, keyword)| distance > 0 && distance <= 1 + keyword.len() / 6)
        .min_by_key(|&(distance, _)| distance)
        .map(|(_, keyword)| keyword)
}

/// Levenshtein distance between two short ASCII words.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b_bytes = b.as_bytes();
    let mut previous: Vec<usize> = (0..=b_bytes.len()).collect();
    for (i, a_byte) in a.bytes().enumerate() {
        let mut current = vec![i + 1];
        for (j, b_byte) in b_bytes.iter().enumerate() {
            let substitution = previous[j] + usize::from(a_byte != *b_byte);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b_bytes.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Checks that `text` fails to parse with a message that starts with
    /// `start` and contains each of `parts`.
    fn assert_error(text: &str, start: &str, parts: &[&str]) {
        let source = SourceFile::from_text("t.scn", Path::new("."), text.to_string());
        let message = parse_statements(&source)
            .expect_err("must fail")
            .to_string();
        assert!(message.starts_with(start), "{message}");
        for part in parts {
            assert!(message.contains(part), "{message}");
        }
    }

    #[test]
    fn keyword_as_class_name_is_named() {
        assert_error(
            "class red is sphere at (0,0,0)",
            "t.scn:1:7: found the keyword 'red', expected a class name",
            &["keywords cannot be class names"],
        );
    }

    #[test]
    fn colour_words_out_of_order() {
        assert_error(
            "background vivid very light red",
            "t.scn:1:18: found the keyword 'very', expected a hue name",
            &[],
        );
    }

    #[test]
    fn unclosed_parenthesis_points_at_the_opening() {
        assert_error(
            "object is (sphere at (0,0,0) + cone at (1,1,1)\n",
            "t.scn:",
            &[
                "found the end of the file, expected",
                "the '(' at line 1, column 11 is not closed",
            ],
        );
    }

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(closest_keyword("camrea"), Some("camera"));
        assert_eq!(closest_keyword("zebra"), None);
    }
    /// A file parsed in parts gives what one parse of the whole file gives:
    /// the same statements, or the same error, wherever a seeded edit puts
    /// the error (inside a part, at a part's end, in the last part).
    #[test]
    fn parts_parse_as_the_whole_file_does() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move |below: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % below as u64) as usize
        };
        let mut text =
            String::from("camera at (0, 10, 40)\nclass ball is red sphere at (0, 0, 0)\n");
        let mut index = 0;
        while text.len() < 3 * PART_BYTES + 12_345 {
            text.push_str(&format!(
                "object is (shiny ball at ({index}.5, 1, -2) + dull blue cube at (1, 2, 3) \
                 scale (1, 2, 3)) - sphere at (0, {index}, 0)\n"
            ));
            index += 1;
        }
        let whole = |text: &str| {
            let source = SourceFile::from_text("t.scn", Path::new("."), text.to_string());
            let mut statements = Vec::new();
            parse_part(
                &source,
                0..source.text.len(),
                &mut statements,
                &TimeContext::default(),
            )
            .map(|()| statements)
            .map_err(|error| error.to_string())
        };
        let parted = |text: &str| {
            let source = SourceFile::from_text("t.scn", Path::new("."), text.to_string());
            parse_statements(&source).map_err(|error| error.to_string())
        };
        let reference = whole(&text).expect("parses");
        assert_eq!(parted(&text).expect("parses"), reference);
        let cuts = check_nesting(&SourceFile::from_text(
            "t.scn",
            Path::new("."),
            text.clone(),
        ))
        .expect("nests");
        assert!(cuts.len() >= 2, "{cuts:?}");
        let edits = [
            "", "(", ")", "at", "object", "@", "1e999", "/*", "\"", "is", "+ +",
        ];
        for round in 0..120 {
            // Half the edits just before a cut: a statement left open there.
            let at = if round % 2 == 0 {
                cuts[next(cuts.len())] - 1 - next(40)
            } else {
                next(text.len())
            };
            let at = (0..=at)
                .rev()
                .find(|at| text.is_char_boundary(*at))
                .unwrap_or(0);
            let removed = next(6);
            let end = (at + removed).min(text.len());
            let mut edited = text.clone();
            edited.replace_range(at..end, edits[next(edits.len())]);
            assert_eq!(parted(&edited), whole(&edited), "round {round}: at {at}");
        }
    }
}
