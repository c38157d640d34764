//! IFC reading behind bimscan's own API, IFC writing, Scan-to-BIM rules.
