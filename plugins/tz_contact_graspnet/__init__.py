"""The ``contact_graspnet`` detector (being written: registers nothing yet)."""
