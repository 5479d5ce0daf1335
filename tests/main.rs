//! End-to-end tests of the artpilot workspace (one binary).
