"""Shared by the re-planner's tests: a warm solver made to fail, as IPOPT reports a failure."""

import dataclasses


class FailingWarm:
    """A warm solver that returns its start unchanged and reports an infeasible problem."""

    def __call__(self, **kw):
        return {"x": kw["x0"], "lam_x": kw.get("lam_x0"), "lam_g": kw.get("lam_g0"), "f": 0.0}

    def stats(self):
        return {"return_status": "Infeasible_Problem_Detected", "iter_count": 1, "success": False}


def fail_warm(rp):
    """``rp`` (a Replanner) with its plain NLP's warm solver replaced by :class:`FailingWarm`."""
    rp._plain = dataclasses.replace(rp._plain, warm=FailingWarm())
    rp._warm = rp._plain.warm
    return rp
