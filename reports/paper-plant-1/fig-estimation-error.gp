# Redraw with: gnuplot fig-estimation-error.gp (in this folder)
set encoding utf8
set terminal svg size 800,500 fixed enhanced font 'Helvetica,12' background '#ffffff'
set output 'fig-estimation-error.svg'
set title 'paper-plant-1: estimation error bound e(T, δ, x_0) (def:e) vs simulation' noenhanced
set xlabel 'T' noenhanced
set ylabel '‖θ̂_T − θ_*‖' noenhanced
set key below noenhanced maxcols 2 width 1 height 1
set grid
set logscale x
set format x '10^{%L}'
set logscale y
set format y '10^{%L}'
plot 'fig-estimation-error.dat' index 0 using 1:2 with lines dashtype 1 linecolor rgb '#000000' linewidth 2 title 'e(T, δ, x_0) (claimed for T ≥ T_0)', \
     'fig-estimation-error.dat' index 1 using 1:2 with lines dashtype 3 linecolor rgb '#999999' linewidth 2 title 'T_0(δ, x_0)', \
     'fig-estimation-error.dat' index 2 using 1:2 with lines dashtype 1 linecolor rgb '#009e73' linewidth 2 title '0.95-quantile (1-δ) of ‖θ̂_T − θ_*‖'
