set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/mt10-study/report/loss_mt10___sub-optimal.png"
set title "training loss, mt10 / sub-optimal"
set xlabel "step"
set ylabel "train/loss (action MSE)"
set key outside right
set grid
plot "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 1 notitle, "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 0 using 1:2 with lines lw 2 lt 1 title "mtdt (1 seed)", "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 2 notitle, "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 1 using 1:2 with lines lw 2 lt 2 title "prompt-dt (1 seed)", "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 3 notitle, "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 2 using 1:2 with lines lw 2 lt 3 title "harmodt-r (1 seed)", "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 3 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 4 notitle, "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 3 using 1:2 with lines lw 2 lt 4 title "harmodt-m (1 seed)", "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 4 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 5 notitle, "results/mt10-study/report/loss_mt10___sub-optimal.dat" index 4 using 1:2 with lines lw 2 lt 5 title "harmodt-f (1 seed)"
