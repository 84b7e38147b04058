//! Ground truth: the label model, its files, and import/export (MOTChallenge, CVAT, CDnet masks).
