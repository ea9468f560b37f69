//! Opening the board `[daq]` names.

use pneuservo_core::config::daq::{DaqBackend, DaqSetup};

use crate::board::{BoardError, DaqBoard};

/// Opens the configured backend, library and device, and resolves the channel map on the board.
pub fn open_board(setup: &DaqSetup) -> Result<DaqBoard, BoardError> {
    let io: Box<dyn crate::board::AnalogIo> = match setup.backend {
        DaqBackend::None => {
            return Err(BoardError::Channel {
                key: "daq.backend".into(),
                value: Some("\"none\"".into()),
                text: format!(
                    "no DAQ board configured; set daq.backend to \"comedi\" or \"daqnavi\" (allowed: {}), \
                     e.g. --config deploy/examples/sim-comedi.toml, or run the plant simulator (`pneuservo up --plant sim`)",
                    DaqBackend::ALLOWED
                ),
            })
        }
        DaqBackend::Comedi => Box::new(crate::comedi::ComediIo::open(setup)?),
        DaqBackend::Daqnavi => Box::new(crate::daqnavi::DaqNaviIo::open(setup)?),
    };
    Ok(DaqBoard::new(io, setup))
}

#[cfg(test)]
mod tests {
    use pneuservo_core::config::daq::{DaqBackend, DaqConfig, DaqSetup};

    fn setup(edit: impl FnOnce(&mut DaqConfig)) -> DaqSetup {
        let mut c = DaqConfig::default();
        edit(&mut c);
        DaqSetup::new(&c).expect("valid")
    }

    #[test]
    fn refuses_without_a_board() {
        let e = super::open_board(&setup(|_| {})).expect_err("refused").to_string();
        assert!(e.contains("daq.backend") && e.contains("comedi"), "{e}");
    }

    #[test]
    fn a_missing_library_names_itself_the_backend_and_the_package() {
        let e = super::open_board(&setup(|c| {
            c.backend = DaqBackend::Comedi;
            c.library = Some("libcomedi-not-here.so.0".into());
        }))
        .expect_err("no library")
        .to_string();
        assert!(e.contains("libcomedi-not-here.so.0") && e.contains("comedi backend") && e.contains("libcomedi0"), "{e}");
    }
}
