"""Checks shared by the plot tests (tests/interface/test_plot.py, test_plot2d.py)."""

LONG_TITLE = ("Rondon et al. (2011) column collapse, loose (H0 = 4.8 cm, phi0 = 0.55): fast "
              "collapse, positive excess pore pressure, runout ~ 21 cm, a title far wider "
              "than any figure")


def assert_texts_inside(fig):
    """Every visible text (titles, labels, ticks, stamps) lies inside the rendered frame."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    texts = list(fig.texts) + [fig._suptitle] if fig._suptitle else list(fig.texts)
    for ax in fig.axes:
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label] + list(ax.texts)
        for axis in (ax.xaxis, ax.yaxis):                     # the ticks that are drawn
            lo, hi = sorted(axis.get_view_interval())
            texts += [tick.label1 for tick in axis.get_major_ticks()
                      if lo - 1e-9 * (hi - lo) <= tick.get_loc() <= hi + 1e-9 * (hi - lo)]
    checked = 0
    for text in texts:
        if not text.get_visible() or not text.get_text():
            continue
        box = text.get_window_extent(renderer)
        assert box.x0 >= frame.x0 - 0.5 and box.x1 <= frame.x1 + 0.5, text.get_text()
        assert box.y0 >= frame.y0 - 0.5 and box.y1 <= frame.y1 + 0.5, text.get_text()
        checked += 1
    assert checked > 5
