//! Keys → actions. Pure: the same key and view state always give the same action.
//! The help overlay ([`super::widgets::help`]) lists the same bindings from [`BINDINGS`].

use crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

use super::state::{Action, UiState};

/// Replay jump steps, s.
pub const JUMP_SHORT_S: f64 = 60.0;
pub const JUMP_LONG_S: f64 = 600.0;

/// Key, what it does, and whether it only works in replay: the help overlay's table.
pub const BINDINGS: &[(&str, &str, bool)] = &[
    ("q  Ctrl-C", "quit", false),
    ("?", "help on / off", false),
    ("Esc", "close help / detail", false),
    ("← →  Tab", "select vehicle", false),
    ("1 … 9", "select the n-th vehicle shown", false),
    ("PgDn PgUp", "next / previous page of vehicles", false),
    ("Enter  d", "detail view (power breakdown)", false),
    ("f", "freeze / unfreeze the display", false),
    ("h  H", "heating level: selected / all", false),
    ("a  A", "air-conditioning level: selected / all", false),
    ("c", "start / stop charging (selected)", false),
    ("r", "start / stop recording", false),
    ("Space  p", "pause / resume", true),
    ("+  -", "replay faster / slower", true),
    ("j  J", "jump forward 1 min / 10 min", true),
];

/// Map one terminal key event to an action. Releases are ignored (Windows reports them).
#[must_use]
pub fn map(key: KeyEvent, ui: &UiState) -> Option<Action> {
    if key.kind == KeyEventKind::Release {
        return None;
    }
    if key.modifiers.contains(KeyModifiers::CONTROL) {
        return matches!(key.code, KeyCode::Char('c')).then_some(Action::Quit);
    }
    let replay = ui.replay.is_some();
    // While help is shown only quitting and closing it do anything.
    if ui.help {
        return match key.code {
            KeyCode::Char('q') => Some(Action::Quit),
            KeyCode::Char('?') => Some(Action::ToggleHelp),
            KeyCode::Esc => Some(Action::Back),
            _ => None,
        };
    }
    let action = match key.code {
        KeyCode::Char('q') => Action::Quit,
        KeyCode::Char('?') => Action::ToggleHelp,
        KeyCode::Esc => Action::Back,
        KeyCode::Right | KeyCode::Tab => Action::SelectNext,
        KeyCode::Left | KeyCode::BackTab => Action::SelectPrev,
        KeyCode::Char(d @ '1'..='9') => Action::Select(usize::from(d as u8 - b'1')),
        KeyCode::PageDown => Action::NextPage,
        KeyCode::PageUp => Action::PrevPage,
        KeyCode::Enter | KeyCode::Char('d') => Action::ToggleDetail,
        KeyCode::Char('f') => Action::ToggleFreeze,
        KeyCode::Char('h') => Action::CycleHeating { all: false },
        KeyCode::Char('H') => Action::CycleHeating { all: true },
        KeyCode::Char('a') => Action::CycleCooling { all: false },
        KeyCode::Char('A') => Action::CycleCooling { all: true },
        KeyCode::Char('c') => Action::ToggleCharging,
        KeyCode::Char('r') => Action::ToggleRecording,
        KeyCode::Char(' ' | 'p') if replay => Action::TogglePause,
        KeyCode::Char('+' | '=' | ']') if replay => Action::Faster,
        KeyCode::Char('-' | '[') if replay => Action::Slower,
        KeyCode::Char('j') if replay => Action::JumpForward {
            seconds: JUMP_SHORT_S,
        },
        KeyCode::Char('J') if replay => Action::JumpForward {
            seconds: JUMP_LONG_S,
        },
        _ => return None,
    };
    Some(action)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::state::UiOptions;

    fn key(code: KeyCode) -> KeyEvent {
        KeyEvent::new(code, KeyModifiers::NONE)
    }

    fn live() -> UiState {
        UiState::new(&UiOptions::default())
    }

    fn replay() -> UiState {
        UiState::new(&UiOptions {
            replay_speed: Some(1.0),
            ..UiOptions::default()
        })
    }

    #[test]
    fn basic_keys() {
        let ui = live();
        assert_eq!(map(key(KeyCode::Char('q')), &ui), Some(Action::Quit));
        assert_eq!(
            map(
                KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL),
                &ui
            ),
            Some(Action::Quit)
        );
        assert_eq!(
            map(key(KeyCode::Char('c')), &ui),
            Some(Action::ToggleCharging)
        );
        assert_eq!(map(key(KeyCode::Right), &ui), Some(Action::SelectNext));
        assert_eq!(map(key(KeyCode::BackTab), &ui), Some(Action::SelectPrev));
        assert_eq!(map(key(KeyCode::Char('3')), &ui), Some(Action::Select(2)));
        assert_eq!(map(key(KeyCode::Enter), &ui), Some(Action::ToggleDetail));
        assert_eq!(
            map(key(KeyCode::Char('H')), &ui),
            Some(Action::CycleHeating { all: true })
        );
        assert_eq!(
            map(key(KeyCode::Char('a')), &ui),
            Some(Action::CycleCooling { all: false })
        );
        assert_eq!(map(key(KeyCode::Char('x')), &ui), None);
    }

    #[test]
    fn releases_are_ignored() {
        let mut k = key(KeyCode::Char('q'));
        k.kind = KeyEventKind::Release;
        assert_eq!(map(k, &live()), None);
    }

    #[test]
    fn replay_keys_only_in_replay() {
        for code in [
            KeyCode::Char(' '),
            KeyCode::Char('+'),
            KeyCode::Char('-'),
            KeyCode::Char('j'),
        ] {
            assert_eq!(map(key(code), &live()), None, "{code:?}");
        }
        let ui = replay();
        assert_eq!(map(key(KeyCode::Char(' ')), &ui), Some(Action::TogglePause));
        assert_eq!(map(key(KeyCode::Char('+')), &ui), Some(Action::Faster));
        assert_eq!(map(key(KeyCode::Char('-')), &ui), Some(Action::Slower));
        assert_eq!(
            map(key(KeyCode::Char('J')), &ui),
            Some(Action::JumpForward { seconds: 600.0 })
        );
    }

    #[test]
    fn help_swallows_other_keys() {
        let mut ui = live();
        ui.help = true;
        assert_eq!(map(key(KeyCode::Char('c')), &ui), None);
        assert_eq!(map(key(KeyCode::Right), &ui), None);
        assert_eq!(map(key(KeyCode::Esc), &ui), Some(Action::Back));
        assert_eq!(map(key(KeyCode::Char('q')), &ui), Some(Action::Quit));
    }

    /// Every key the help overlay lists does something (in the right mode).
    #[test]
    fn help_table_matches_the_map() {
        let samples = [
            KeyCode::Char('q'),
            KeyCode::Char('?'),
            KeyCode::Esc,
            KeyCode::Right,
            KeyCode::Char('1'),
            KeyCode::PageDown,
            KeyCode::Enter,
            KeyCode::Char('f'),
            KeyCode::Char('h'),
            KeyCode::Char('a'),
            KeyCode::Char('c'),
            KeyCode::Char('r'),
            KeyCode::Char(' '),
            KeyCode::Char('+'),
            KeyCode::Char('j'),
        ];
        assert_eq!(samples.len(), BINDINGS.len());
        for (code, (_, what, _)) in samples.into_iter().zip(BINDINGS) {
            assert!(map(key(code), &replay()).is_some(), "{what}");
        }
    }
}
