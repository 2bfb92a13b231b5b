# Redraw with: gnuplot fig-ledger-tornado.gp (in this folder)
set encoding utf8
set terminal svg size 800,920 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-ledger-tornado.svg'
set multiplot layout 2,1
set title 'informative-corner: one link at a time, Δlog10 τ_0'' (largest on top; S solid, C hatched, X outlined, O and U cross-hatched)' noenhanced
set xlabel 'Δlog10 τ_0''' noenhanced
set ylabel 'link (rank)' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
plot 'fig-ledger-tornado.dat' index 0 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'bmsb (S): -0.66', \
     'fig-ledger-tornado.dat' index 1 using 1:2 with filledcurves closed fillstyle pattern 4 border dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'estim-envelope (C): -1.76'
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
set title 'one link at a time, Δlog10 B(τ*) at τ* = 1e+06' noenhanced
set xlabel 'Δlog10 B(τ*)' noenhanced
set ylabel 'link (rank)' noenhanced
plot 'fig-ledger-tornado.dat' index 2 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'noise-joint (S): -0.00', \
     'fig-ledger-tornado.dat' index 3 using 1:2 with filledcurves closed fillstyle solid 0.5 border dashtype 1 linecolor rgb '#009e73' linewidth 2 title 'ce-error (S): -0.03'
unset multiplot
