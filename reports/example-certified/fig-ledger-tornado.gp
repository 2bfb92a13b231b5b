# Redraw with: gnuplot fig-ledger-tornado.gp (in this folder)
set encoding utf8
set terminal svg size 800,920 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-ledger-tornado.svg'
set multiplot layout 2,1
set title 'example-certified: one link at a time, Δlog10 τ_0'' (largest on top; S solid, C hatched, X outlined, O and U cross-hatched)' noenhanced
set xlabel 'Δlog10 τ_0''' noenhanced
set ylabel 'link (rank)' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
plot 'fig-ledger-tornado.dat' index 0 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'gram-upper (S): -0.21', \
     'fig-ledger-tornado.dat' index 1 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'noise-joint (S): -0.32', \
     'fig-ledger-tornado.dat' index 2 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'nominal-drift (S): -0.78', \
     'fig-ledger-tornado.dat' index 3 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'ce-error (S): -3.31', \
     'fig-ledger-tornado.dat' index 4 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'bmsb (S): -3.87', \
     'fig-ledger-tornado.dat' index 5 using 1:2 with filledcurves closed fillstyle pattern 1 border dashtype 1 linecolor rgb '#e69f00' linewidth 2 title 'estim-constants (O): -3.99', \
     'fig-ledger-tornado.dat' index 6 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'estim-envelope (X): -12.19'
unset logscale
unset nonlinear y
unset object
unset label
set format x '% h'
set format y '% h'
set autoscale
set xtics autofreq
set ytics autofreq
set mxtics default
set mytics default
set title 'one link at a time, Δlog10 B(τ*) at τ* = 5000' noenhanced
set xlabel 'Δlog10 B(τ*)' noenhanced
set ylabel 'link (rank)' noenhanced
plot 'fig-ledger-tornado.dat' index 7 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'gram-upper (S): -0.21', \
     'fig-ledger-tornado.dat' index 8 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'noise-joint (S): -0.33', \
     'fig-ledger-tornado.dat' index 9 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'nominal-drift (S): -0.75', \
     'fig-ledger-tornado.dat' index 10 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'growth (S): -1.22', \
     'fig-ledger-tornado.dat' index 11 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'ce-error (S): -3.31', \
     'fig-ledger-tornado.dat' index 12 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'bmsb (S): -3.87', \
     'fig-ledger-tornado.dat' index 13 using 1:2 with filledcurves closed fillstyle pattern 1 border dashtype 1 linecolor rgb '#e69f00' linewidth 2 title 'estim-constants (O): -3.99', \
     'fig-ledger-tornado.dat' index 14 using 1:2 with lines dashtype 1 linecolor rgb '#d55e00' linewidth 2 title 'estim-envelope (X): -12.19', \
     'fig-ledger-tornado.dat' index 15 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'fold-K (S): -17.92'
unset multiplot
