//! Advantech DAQNavi (`libbiodaq.so`), loaded at run time. Its ANSI-C interface (`bdaqctrl.h`
//! with `_BDAQ_C_INTERFACE`, DAQNavi 4) exports one symbol, `AdxDaqNaviLibInitialize`, which
//! returns the library's function tables; the header's `InstantAiCtrl_*` functions are inline
//! calls through them. This module binds the entries the backend uses, by the table indices and
//! C types of `pneuservo_board_ffi::daqnavi` (the simulated board builds its tables from the
//! same). Every `unsafe` of the daqnavi backend is in this file.

use std::ffi::c_void;
use std::rc::Rc;

use libloading::Library;

pub use crate::board::LoadError;

use pneuservo_board_ffi::daqnavi::{
    index, is_error, to_wide, AnyFn, CreateFn, DaqNaviLib, DeviceInformation, DisposeFn, EnumToStringFn, ErrorCode, GetI32Fn, GetItemFn, GetPtrFn,
    InitializeFn, SelectFn, SetRangeFn, MAX_DEVICE_DESC_LEN, MODE_WRITE, SCE_INSTANT_AI, SCE_INSTANT_AO, SUCCESS,
};

/// The loaded library and its tables (valid while `_lib` lives, which is as long as this).
pub struct DaqNavi {
    tables: *const DaqNaviLib,
    _lib: Library,
}

impl std::fmt::Debug for DaqNavi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("DaqNavi")
    }
}

/// An instant AI or AO control (`InstantAiCtrl *` / `InstantAoCtrl *`), disposed on drop.
#[derive(Debug)]
pub struct Ctrl {
    lib: Rc<DaqNavi>,
    obj: *mut c_void,
    ai: bool,
}

impl DaqNavi {
    pub fn load(library: &str) -> Result<DaqNavi, LoadError> {
        // SAFETY: loading libbiodaq runs its initialisers; nothing else is done.
        let lib = unsafe { Library::new(library) }.map_err(|e| LoadError::Library(e.to_string()))?;
        // SAFETY: AdxDaqNaviLibInitialize is `DaqNaviLib const * AdxDaqNaviLibInitialize()`.
        let init: InitializeFn = unsafe { *lib.get::<InitializeFn>(b"AdxDaqNaviLibInitialize\0").map_err(|e| LoadError::Symbol("AdxDaqNaviLibInitialize", e.to_string()))? };
        // SAFETY: a call without arguments; the result is checked for null below.
        let tables = unsafe { init() };
        if tables.is_null() {
            return Err(LoadError::Symbol("AdxDaqNaviLibInitialize", "it returned no function tables".into()));
        }
        Ok(DaqNavi { tables, _lib: lib })
    }

    /// Entry `i` of a table, cast to its C type `F`.
    ///
    /// # Safety
    /// `F` must be the entry's exact function type in bdaqctrl.h.
    unsafe fn entry<F: Copy>(&self, table: fn(&DaqNaviLib) -> *const *const c_void, i: usize) -> F {
        // SAFETY: `tables` came from AdxDaqNaviLibInitialize and stays valid while the library
        // is loaded; the tables are at least as long as the header's highest index used here.
        unsafe {
            let p = *table(&*self.tables).add(i);
            std::mem::transmute_copy::<*const c_void, F>(&p)
        }
    }

    /// DAQNavi's name of an error code (`AdxEnumToString("ErrorCode", ...)`).
    pub fn error_text(&self, code: ErrorCode) -> String {
        let name = to_wide("ErrorCode");
        let mut buf = [0 as libc::wchar_t; 128];
        // SAFETY: Global[3] is `ErrorCode (wchar_t const *, int32, int32, wchar_t *)`; both
        // buffers are valid for the given lengths.
        let rc = unsafe { self.entry::<EnumToStringFn>(|t| t.global, index::GBL_ENUM_TO_STRING)(name.as_ptr(), code as i32, buf.len() as i32, buf.as_mut_ptr()) };
        let text: String = buf.iter().take_while(|c| **c != 0).filter_map(|c| char::from_u32(*c as u32)).collect();
        if rc == SUCCESS && !text.is_empty() {
            format!("{text} (0x{code:08X})")
        } else {
            format!("DAQNavi error 0x{code:08X}")
        }
    }

    /// `InstantAiCtrl_Create` / `InstantAoCtrl_Create` (via `DaqCtrlBase_Create`).
    pub fn create(self: &Rc<Self>, ai: bool) -> Option<Ctrl> {
        // SAFETY: Base[91] is `DaqCtrlBase * (Scenario)`.
        let obj = unsafe { self.entry::<CreateFn>(|t| t.base, index::BASE_CREATE)(if ai { SCE_INSTANT_AI } else { SCE_INSTANT_AO }) };
        (!obj.is_null()).then(|| Ctrl { lib: Rc::clone(self), obj, ai })
    }
}

fn check(lib: &DaqNavi, rc: ErrorCode) -> Result<(), String> {
    // Warnings (0xA...) are not failures.
    if !is_error(rc) {
        Ok(())
    } else {
        Err(lib.error_text(rc))
    }
}

impl Ctrl {
    /// `Instant{Ai,Ao}Ctrl_setSelectedDevice` by description, ModeWrite.
    pub fn select_device(&self, description: &str) -> Result<(), String> {
        let mut info = DeviceInformation { device_number: -1, device_mode: MODE_WRITE, module_index: 0, description: [0; MAX_DEVICE_DESC_LEN] };
        for (d, c) in info.description.iter_mut().zip(to_wide(description)).take(MAX_DEVICE_DESC_LEN - 1) {
            *d = c;
        }
        // SAFETY: Base[86] is `ErrorCode (void *, DeviceInformation const *)`; `info` outlives the call.
        check(&self.lib, unsafe { self.lib.entry::<SelectFn>(|t| t.base, index::BASE_SET_SELECTED_DEVICE)(self.obj, &info) })
    }

    pub fn channel_count(&self) -> i32 {
        let i = if self.ai { index::AI_GET_CHANNEL_COUNT } else { index::AO_GET_CHANNEL_COUNT };
        let table = if self.ai { |t: &DaqNaviLib| t.ai } else { |t: &DaqNaviLib| t.ao };
        // SAFETY: Ai[60] / Ao[27] are `int32 (void *)`.
        unsafe { self.lib.entry::<GetI32Fn>(table, i)(self.obj) }
    }

    /// The converter resolution, bits (`AiFeatures_getResolution` / `AoFeatures_getResolution`).
    pub fn resolution_bits(&self) -> i32 {
        let (features, resolution) = if self.ai { (index::AI_GET_FEATURES, index::AI_FEATURES_GET_RESOLUTION) } else { (index::AO_GET_FEATURES, index::AO_FEATURES_GET_RESOLUTION) };
        let table = if self.ai { |t: &DaqNaviLib| t.ai } else { |t: &DaqNaviLib| t.ao };
        // SAFETY: Ai[58] / Ao[25] are `AiFeatures * (void *)` / `AoFeatures * (void *)`; Ai[22] /
        // Ao[5] are `int32 (void *)` on that object.
        unsafe {
            let f = self.lib.entry::<GetPtrFn>(table, features)(self.obj);
            if f.is_null() {
                return 0;
            }
            self.lib.entry::<GetI32Fn>(table, resolution)(f)
        }
    }

    /// `AiChannel_setValueRange` / `AoChannel_setValueRange` on channel `channel` of `getChannels`.
    pub fn set_value_range(&self, channel: i32, value_range: i32) -> Result<(), String> {
        let (get_channels, set_range) = if self.ai { (index::AI_GET_CHANNELS, index::AI_CHANNEL_SET_VALUE_RANGE) } else { (index::AO_GET_CHANNELS, index::AO_CHANNEL_SET_VALUE_RANGE) };
        let table = if self.ai { |t: &DaqNaviLib| t.ai } else { |t: &DaqNaviLib| t.ao };
        // SAFETY: getChannels is `IArray * (void *)`; Base[1] `int32 (IArray *)`; Base[2]
        // `void * (IArray *, int32)`, called with an index below the length; setValueRange is
        // `ErrorCode (void *, ValueRange)` on that channel object.
        unsafe {
            let channels = self.lib.entry::<GetPtrFn>(table, get_channels)(self.obj);
            if channels.is_null() {
                return Err("the control has no channel collection".into());
            }
            let n = self.lib.entry::<GetI32Fn>(|t| t.base, index::BASE_ARRAY_GET_LENGTH)(channels);
            if channel < 0 || channel >= n {
                return Err(format!("the device has channels 0 to {}", n - 1));
            }
            let item = self.lib.entry::<GetItemFn>(|t| t.base, index::BASE_ARRAY_GET_ITEM)(channels, channel);
            check(&self.lib, self.lib.entry::<SetRangeFn>(table, set_range)(item, value_range))
        }
    }

    /// `InstantAiCtrl_ReadAny` of one channel, scaled (V).
    pub fn read_scaled(&self, channel: i32) -> Result<f64, String> {
        let mut v = f64::NAN;
        // SAFETY: Ai[61] is `ErrorCode (void *, int32, int32, void *, double *)`; a null raw
        // buffer asks for scaled data only, into one valid double.
        check(&self.lib, unsafe { self.lib.entry::<AnyFn>(|t| t.ai, index::AI_READ_ANY)(self.obj, channel, 1, std::ptr::null_mut(), &mut v) })?;
        Ok(v)
    }

    /// `InstantAoCtrl_WriteAny` of one channel, scaled (V).
    pub fn write_scaled(&self, channel: i32, volts: f64) -> Result<(), String> {
        let mut v = volts;
        // SAFETY: Ao[32] is `ErrorCode (void *, int32, int32, void *, double *)`; one valid double.
        check(&self.lib, unsafe { self.lib.entry::<AnyFn>(|t| t.ao, index::AO_WRITE_ANY)(self.obj, channel, 1, std::ptr::null_mut(), &mut v) })
    }
}

impl Drop for Ctrl {
    fn drop(&mut self) {
        // SAFETY: Base[84] is `void (void *)`; the control is disposed exactly once, here.
        unsafe { self.lib.entry::<DisposeFn>(|t| t.base, index::BASE_DISPOSE)(self.obj) }
    }
}
