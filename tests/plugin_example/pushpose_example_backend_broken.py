"""A deliberately broken plugin: importing it fails, as a plugin with a missing dependency would."""

import pushpose_dependency_that_is_not_installed  # noqa: F401
