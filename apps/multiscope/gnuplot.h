#pragma once
// Plots through gnuplot (Debian's gnuplot-nox), fed a script on its standard
// input, rather than drawing axes by hand.
#include <string>

namespace multiscope::cli {

// Runs gnuplot on `script`. Throws InputError naming `what` when gnuplot is
// missing or fails (its first error line).
void run_gnuplot(const std::string& script, const std::string& what);

// A gnuplot single-quoted string literal.
std::string gnuplot_quote(const std::string& s);

// Chooses pngcairo, or the plain png terminal where gnuplot lacks cairo.
std::string gnuplot_png_terminal(int width_px, int height_px);

}  // namespace multiscope::cli
