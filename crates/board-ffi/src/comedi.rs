//! comedilib (`include/comedilib.h`, `comedi.h`): the subset the DAQ bridge uses.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `lsampl_t`.
pub type LsamplT = c_uint;

/// `comedi_range`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ComediRange {
    pub min: f64,
    pub max: f64,
    pub unit: c_uint,
}

/// `comedi_insn`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct ComediInsn {
    pub insn: c_uint,
    pub n: c_uint,
    pub data: *mut LsamplT,
    pub subdev: c_uint,
    pub chanspec: c_uint,
    pub unused: [c_uint; 3],
}

/// `comedi_insnlist`.
#[repr(C)]
#[derive(Debug)]
pub struct ComediInsnlist {
    pub n_insns: c_uint,
    pub insns: *mut ComediInsn,
}

/// `INSN_MASK_READ`, `INSN_MASK_WRITE`.
const INSN_MASK_READ: c_uint = 0x0400_0000;
const INSN_MASK_WRITE: c_uint = 0x0800_0000;
/// `INSN_READ` = 0 | INSN_MASK_READ.
pub const INSN_READ: c_uint = INSN_MASK_READ;
/// `INSN_WRITE` = 1 | INSN_MASK_WRITE.
pub const INSN_WRITE: c_uint = 1 | INSN_MASK_WRITE;

/// `enum comedi_subdevice_type`.
pub const SUBD_AI: c_int = 1;
pub const SUBD_AO: c_int = 2;
pub const SUBD_DI: c_int = 3;
pub const SUBD_DO: c_int = 4;
pub const SUBD_COUNTER: c_int = 6;
/// `UNIT_volt`.
pub const UNIT_VOLT: c_uint = 0;
/// `AREF_GROUND`.
pub const AREF_GROUND: c_uint = 0;

/// `CR_PACK(chan, rng, aref)`.
pub fn cr_pack(chan: u32, range: u32, aref: u32) -> c_uint {
    ((aref & 0x3) << 24) | ((range & 0xff) << 16) | chan
}

/// `CR_CHAN(a)`, `CR_RANGE(a)`.
pub fn cr_chan_range(chanspec: c_uint) -> (c_uint, c_uint) {
    (chanspec & 0xffff, (chanspec >> 16) & 0xff)
}

/// `comedi_t *comedi_open(const char *filename);`
pub type OpenFn = unsafe extern "C" fn(*const c_char) -> *mut c_void;
/// `int comedi_close(comedi_t *it);`
pub type CloseFn = unsafe extern "C" fn(*mut c_void) -> c_int;
/// `int comedi_find_subdevice_by_type(comedi_t *it, int type, unsigned int start_subdevice);`
pub type FindSubdeviceFn = unsafe extern "C" fn(*mut c_void, c_int, c_uint) -> c_int;
/// `int comedi_get_n_channels(comedi_t *it, unsigned int subdevice);`
pub type NChannelsFn = unsafe extern "C" fn(*mut c_void, c_uint) -> c_int;
/// `int comedi_get_n_ranges(comedi_t *it, unsigned int subdevice, unsigned int chan);`
pub type NRangesFn = unsafe extern "C" fn(*mut c_void, c_uint, c_uint) -> c_int;
/// `lsampl_t comedi_get_maxdata(comedi_t *it, unsigned int subdevice, unsigned int chan);`
pub type MaxdataFn = unsafe extern "C" fn(*mut c_void, c_uint, c_uint) -> LsamplT;
/// `comedi_range *comedi_get_range(comedi_t *it, unsigned int subdevice, unsigned int chan, unsigned int range);`
pub type RangeFn = unsafe extern "C" fn(*mut c_void, c_uint, c_uint, c_uint) -> *mut ComediRange;
/// `int comedi_data_read(comedi_t *it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref, lsampl_t *data);`
pub type DataReadFn = unsafe extern "C" fn(*mut c_void, c_uint, c_uint, c_uint, c_uint, *mut LsamplT) -> c_int;
/// `int comedi_data_write(comedi_t *it, unsigned int subd, unsigned int chan, unsigned int range, unsigned int aref, lsampl_t data);`
pub type DataWriteFn = unsafe extern "C" fn(*mut c_void, c_uint, c_uint, c_uint, c_uint, LsamplT) -> c_int;
/// `int comedi_do_insnlist(comedi_t *it, comedi_insnlist *il);`
pub type InsnlistFn = unsafe extern "C" fn(*mut c_void, *mut ComediInsnlist) -> c_int;
/// `int comedi_errno(void);`
pub type ErrnoFn = unsafe extern "C" fn() -> c_int;
/// `const char *comedi_strerror(int errnum);`
pub type StrerrorFn = unsafe extern "C" fn(c_int) -> *const c_char;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chanspec_packs_and_unpacks() {
        let spec = cr_pack(5, 2, AREF_GROUND);
        assert_eq!(cr_chan_range(spec), (5, 2));
        assert_eq!(cr_pack(1, 0, 1), (1 << 24) | 1);
    }
}
