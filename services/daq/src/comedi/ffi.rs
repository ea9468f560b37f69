//! libcomedi, loaded at run time: only the functions the backend uses, with the C declarations
//! of `pneuservo_board_ffi::comedi` (the simulated board exports the same). Every `unsafe` of
//! the comedi backend is in this file.

use std::ffi::{c_int, c_uint, c_void, CStr, CString};

use libloading::Library;

pub use crate::board::LoadError;

use pneuservo_board_ffi::comedi::{
    cr_pack, CloseFn, ComediInsn, ComediInsnlist, DataReadFn, DataWriteFn, ErrnoFn, FindSubdeviceFn, InsnlistFn, LsamplT, MaxdataFn, NChannelsFn,
    NRangesFn, OpenFn, RangeFn, StrerrorFn, AREF_GROUND, INSN_READ,
};
pub use pneuservo_board_ffi::comedi::{ComediRange, SUBD_AI, SUBD_AO, UNIT_VOLT};

/// The loaded library. The function pointers stay valid while `_lib` is alive (it is dropped
/// last, with the struct).
pub struct Comedi {
    open: OpenFn,
    close: CloseFn,
    find_subdevice_by_type: FindSubdeviceFn,
    get_n_channels: NChannelsFn,
    get_n_ranges: NRangesFn,
    get_maxdata: MaxdataFn,
    get_range: RangeFn,
    data_read: DataReadFn,
    data_write: DataWriteFn,
    do_insnlist: InsnlistFn,
    errno: ErrnoFn,
    strerror: StrerrorFn,
    _lib: Library,
}

impl std::fmt::Debug for Comedi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Comedi")
    }
}

/// An open device (`comedi_t *`), closed on drop.
#[derive(Debug)]
pub struct Device {
    lib: Comedi,
    it: *mut c_void,
}

impl Comedi {
    /// Loads `library` (a path or a soname).
    pub fn load(library: &str) -> Result<Comedi, LoadError> {
        // SAFETY: loading libcomedi runs its (trivial) initialisers; nothing else is done.
        let lib = unsafe { Library::new(library) }.map_err(|e| LoadError::Library(e.to_string()))?;
        macro_rules! sym {
            ($name:literal, $ty:ty) => {{
                // SAFETY: the symbol is comedilib's function of exactly this C signature
                // (comedilib.h); the pointer is used only while `lib` lives in the same struct.
                let s: Result<libloading::Symbol<$ty>, _> = unsafe { lib.get(concat!($name, "\0").as_bytes()) };
                *s.map_err(|e| LoadError::Symbol($name, e.to_string()))?
            }};
        }
        Ok(Comedi {
            open: sym!("comedi_open", OpenFn),
            close: sym!("comedi_close", CloseFn),
            find_subdevice_by_type: sym!("comedi_find_subdevice_by_type", FindSubdeviceFn),
            get_n_channels: sym!("comedi_get_n_channels", NChannelsFn),
            get_n_ranges: sym!("comedi_get_n_ranges", NRangesFn),
            get_maxdata: sym!("comedi_get_maxdata", MaxdataFn),
            get_range: sym!("comedi_get_range", RangeFn),
            data_read: sym!("comedi_data_read", DataReadFn),
            data_write: sym!("comedi_data_write", DataWriteFn),
            do_insnlist: sym!("comedi_do_insnlist", InsnlistFn),
            errno: sym!("comedi_errno", ErrnoFn),
            strerror: sym!("comedi_strerror", StrerrorFn),
            _lib: lib,
        })
    }

    /// comedilib's text for its last error.
    fn last_error(&self) -> String {
        // SAFETY: comedi_errno takes nothing; comedi_strerror returns a static NUL-terminated
        // string (or null), copied at once.
        unsafe {
            let errnum = (self.errno)();
            let text = (self.strerror)(errnum);
            if text.is_null() {
                format!("comedi error {errnum}")
            } else {
                CStr::from_ptr(text).to_string_lossy().into_owned()
            }
        }
    }

    /// `comedi_open`.
    pub fn open(self, device: &str) -> Result<Device, (Comedi, String)> {
        let Ok(name) = CString::new(device) else {
            return Err((self, "the name contains a NUL byte".into()));
        };
        // SAFETY: `name` is a valid NUL-terminated string for the duration of the call.
        let it = unsafe { (self.open)(name.as_ptr()) };
        if it.is_null() {
            let text = self.last_error();
            return Err((self, text));
        }
        Ok(Device { lib: self, it })
    }
}

impl Device {
    fn check(&self, rc: c_int) -> Result<c_int, String> {
        if rc < 0 {
            Err(self.lib.last_error())
        } else {
            Ok(rc)
        }
    }

    pub fn find_subdevice_by_type(&self, kind: c_int, start: u32) -> Result<u32, String> {
        // SAFETY: `it` is an open device; plain integer arguments.
        self.check(unsafe { (self.lib.find_subdevice_by_type)(self.it, kind, start) }).map(|s| s as u32)
    }

    pub fn n_channels(&self, subdevice: u32) -> Result<u32, String> {
        // SAFETY: as above.
        self.check(unsafe { (self.lib.get_n_channels)(self.it, subdevice) }).map(|n| n as u32)
    }

    pub fn n_ranges(&self, subdevice: u32, channel: u32) -> Result<u32, String> {
        // SAFETY: as above.
        self.check(unsafe { (self.lib.get_n_ranges)(self.it, subdevice, channel) }).map(|n| n as u32)
    }

    /// `comedi_get_maxdata` (0 is its error value).
    pub fn maxdata(&self, subdevice: u32, channel: u32) -> Result<u32, String> {
        // SAFETY: as above.
        match unsafe { (self.lib.get_maxdata)(self.it, subdevice, channel) } {
            0 => Err(self.lib.last_error()),
            m => Ok(m),
        }
    }

    pub fn range(&self, subdevice: u32, channel: u32, range: u32) -> Result<ComediRange, String> {
        // SAFETY: as above; a non-null result points into comedilib's range table, read at once.
        unsafe {
            let r = (self.lib.get_range)(self.it, subdevice, channel, range);
            if r.is_null() {
                Err(self.lib.last_error())
            } else {
                Ok(*r)
            }
        }
    }

    /// `comedi_data_read` with AREF_GROUND: the code.
    pub fn data_read(&self, subdevice: u32, channel: u32, range: u32) -> Result<u32, String> {
        let mut data: LsamplT = 0;
        // SAFETY: `data` is a valid, writable lsampl_t for the duration of the call.
        self.check(unsafe { (self.lib.data_read)(self.it, subdevice, channel, range, AREF_GROUND, &mut data) })?;
        Ok(data)
    }

    /// `comedi_data_write` with AREF_GROUND.
    pub fn data_write(&self, subdevice: u32, channel: u32, range: u32, code: u32) -> Result<(), String> {
        // SAFETY: `it` is an open device; plain integer arguments.
        self.check(unsafe { (self.lib.data_write)(self.it, subdevice, channel, range, AREF_GROUND, code) }).map(|_| ())
    }
}

impl Device {
    /// One `comedi_do_insnlist` of one INSN_READ (one sample, AREF_GROUND) per `(subdevice,
    /// channel, range)`: the codes.
    pub fn read_list<const N: usize>(&self, channels: [(u32, u32, u32); N]) -> Result<[u32; N], String> {
        let mut data = [0 as LsamplT; N];
        let mut insns = [ComediInsn { insn: INSN_READ, n: 1, data: std::ptr::null_mut(), subdev: 0, chanspec: 0, unused: [0; 3] }; N];
        for (i, (insn, (subdev, chan, range))) in insns.iter_mut().zip(channels).enumerate() {
            insn.subdev = subdev;
            insn.chanspec = cr_pack(chan, range, AREF_GROUND);
            insn.data = &mut data[i];
        }
        let mut list = ComediInsnlist { n_insns: N as c_uint, insns: insns.as_mut_ptr() };
        // SAFETY: `list` points at N instructions, each at one writable lsampl_t of `data`; all
        // outlive the call.
        let done = self.check(unsafe { (self.lib.do_insnlist)(self.it, &mut list) })?;
        if done as usize != N {
            return Err(format!("comedi_do_insnlist did {done} of {N} instructions"));
        }
        Ok(data)
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: `it` was returned by comedi_open and is closed exactly once, here.
        unsafe {
            (self.lib.close)(self.it);
        }
    }
}
