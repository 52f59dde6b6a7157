//! (stage under construction: see the module's issue)
