# Redraw with: gnuplot fig-subsampled-state.gp (in this folder)
set encoding utf8
set terminal svg size 800,920 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-subsampled-state.svg'
set multiplot layout 2,1
set title 'informative-corner: bound on |X̄_τ| (Theorem 2 (theorem:stability-bound-all-epsilon)) vs simulation' noenhanced
set xlabel 'τ (sub-sampled time t = κτ; log scale)' noenhanced
set ylabel '|X̄_τ| (axis: log log(1 + |X̄_τ|))' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set logscale x
set format x '10^{%L}'
set mxtics 1
set nonlinear y via log10(log10(1+y)) inverse 10**(10**y)-1
set yrange [0.1:816574.3033]
set ytics ('0.1' 0.1, '0.2' 0.2, '0.5' 0.5, '1' 1, '2' 2, '5' 5, '10' 10, '10^{2}' 100, '10^{4}' 10000)
set mytics 1
set xrange [0.3036576813:58108000]
set xtics add ('0' 0.3036576813)
set object 1 rect from first 0.3036576813, graph 0 to first 200838.3533, graph 1 behind fillcolor rgb '#ececec' fillstyle solid 1.0 noborder
set label 1 'shaded: the bound exceeds 1000 × its limit (vacuous)' at first 0.3036576813, graph 0.62 left offset 0.5,0 front noenhanced
plot 'fig-subsampled-state.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#000000' linewidth 2 title 'bound (holds w.p. ≥ 1-δ at each τ)', \
     'fig-subsampled-state.dat' index 1 using 1:2 with lines dashtype 3 linecolor rgb '#999999' linewidth 2 title 'limit ln(2/δ) + ln N_3', \
     'fig-subsampled-state.dat' index 2 using 1:2 with lines dashtype 5 linecolor rgb '#e69f00' linewidth 2 title 'τ_0''(ε, δ/2, x_0)', \
     'fig-subsampled-state.dat' index 3 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 title 'median', \
     'fig-subsampled-state.dat' index 4 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 title '90th percentile', \
     'fig-subsampled-state.dat' index 5 using 1:2 with lines dashtype 4 linecolor rgb '#009e73' linewidth 2 title '0.95-quantile (1-δ)'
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
set title 'the simulated range τ ≤ 1e+06 (linear |X̄_τ|): the bound is 5.3414 at τ = 1e+06, off this scale' noenhanced
set xlabel 'τ (log scale)' noenhanced
set ylabel '|X̄_τ|' noenhanced
set logscale x
set format x '10^{%L}'
set mxtics 1
set xrange [0.3981071706:1000000]
set xtics add ('0' 0.3981071706)
plot 'fig-subsampled-state.dat' index 6 using 1:2 with lines dashtype 1 linecolor rgb '#0072b2' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 7 using 1:2 with lines dashtype 2 linecolor rgb '#d55e00' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 8 using 1:2 with lines dashtype 4 linecolor rgb '#009e73' linewidth 2 notitle, \
     'fig-subsampled-state.dat' index 9 using 1:2 with lines dashtype 3 linecolor rgb '#999999' linewidth 2 notitle
unset multiplot
